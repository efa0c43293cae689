"""The emulator's vocabulary: the names a configuration chooses among (the controller,
the PWM's modulation and load mode, the scenario) and their indices in the compiled
loop, with no kernel behind them, so that reading a configuration (and ``gpcemu
--help``) loads neither Numba nor numpy.

>>> CONTROLLERS[FIXED], MODULATIONS[BIPOLAR], SCENARIOS
('fixed', 'bipolar', ('step', 'square', 'rocking'))
"""

from typing import Literal, get_args

ControllerName = Literal["float", "fixed", "float32"]
"""The controller implementations a configuration can choose (``sim.controller``)."""
CONTROLLERS: tuple[str, ...] = get_args(ControllerName)
FLOAT = CONTROLLERS.index("float")
FIXED = CONTROLLERS.index("fixed")
FLOAT32 = CONTROLLERS.index("float32")

Modulation = Literal["bipolar", "unipolar"]
"""bipolar: legs A and B complementary, bridge voltage +-V_bus; unipolar: leg B on the
mirrored compare, bridge voltage +V_bus, 0, -V_bus."""
MODULATIONS: tuple[str, ...] = get_args(Modulation)
BIPOLAR = MODULATIONS.index("bipolar")
UNIPOLAR = MODULATIONS.index("unipolar")

LoadMode = Literal["zero", "zero_period"]
"""When the shadow compare loads: at counter zero, or at zero and at counter = period."""
LOAD_MODES: tuple[str, ...] = get_args(LoadMode)
LOAD_ZERO = LOAD_MODES.index("zero")
LOAD_ZERO_PERIOD = LOAD_MODES.index("zero_period")

ScenarioName = Literal["step", "square", "rocking"]
"""A rate step, a square wave of steps, or a rocking base with set-point 0."""
SCENARIOS: tuple[str, ...] = get_args(ScenarioName)
