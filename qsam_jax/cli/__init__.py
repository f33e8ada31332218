"""The `qsam` command line.

```
qsam state AIRCRAFT --airspeed-kt 73 --gamma-deg -6 [--decel-g 0.05] [--json]
qsam trajectory AIRCRAFT --gamma-deg -6 --airspeed-kt 73 [--decel-g 0.05 ...] --out FILE.csv|FILE.nc
qsam trajectory --toml SPEC.toml --out FILE.nc
qsam demo --out DIR
qsam map SPEC.toml [--db FILE.nc] --out DIR
qsam optimize SPEC.toml [--db FILE.nc] --out DIR
qsam spheres build AIRCRAFT --mu ... --alpha-deg ... --out FILE.nc | qsam spheres info FILE.nc
qsam simulate trim AIRCRAFT ... --out DIR | qsam simulate maneuver NAME|FILE.toml --order N --out DIR
```

`main(argv)` runs it in-process and returns the exit status; `python -m qsam_jax.cli` works too.
Every command has `--help`, reports bad input on one line with exit status 2, and writes each
file atomically.
"""

from ._main import main

__all__ = ["main"]
