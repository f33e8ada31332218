"""The lower-order longitudinal flight models of slow maneuvers (section 3.3, eq 3.12-3.39).

One module per job, as diffrax lays out its solvers: `_controls` (what drives the models),
`_base` (the interface and the result), `_equations` (the Appendix-A equations with the
inertial terms, and their Newton solve), `_pitch_rate` (the rotor's response to q, eq 3.36),
`_trapezoid` (eq 3.38), `_blade_element` (the base of the second to fourth order), and one
module per order.
"""

from ._base import AbstractLongitudinalModel, LongitudinalSolution
from ._blade_element import AbstractBladeElementModel, FlightRates
from ._controls import (
    CONTROL_KINDS,
    AbstractControls,
    EffectiveControls,
    ForwardProblem,
    ManeuverKinematics,
    PathControls,
    PitchControls,
)
from ._first_order import FirstOrderModel
from ._fourth_order import FourthOrderModel
from ._pitch_rate import pitch_rate_control_increments
from ._second_order import SecondOrderModel
from ._third_order import ThirdOrderModel

LONGITUDINAL_MODELS: dict[int, type[AbstractLongitudinalModel]] = {
    model.order: model for model in (FirstOrderModel, SecondOrderModel, ThirdOrderModel, FourthOrderModel)
}
