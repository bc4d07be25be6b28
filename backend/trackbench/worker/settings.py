"""What the loop needs besides the plan (`LoopSettings`), checked where it is made: the
vehicle, bench and brakes, the controller, the period and the link timeout, the clock, the
twin's seed and truth."""

from __future__ import annotations

from dataclasses import dataclass, field

from trackbench.bench.truth import TwinTruth
from trackbench.loadsim.controllers import Variant
from trackbench.loadsim.pairs import AxleLayout
from trackbench.loadsim.plant import Bench
from trackbench.pacing import Clock, Pace
from trackbench.physics.brakes import BrakeSystem
from trackbench.physics.parameters import Vehicle
from trackbench.physics.validation import ParameterError
from trackbench.worker.safety import Limit

LINK_TIMEOUT_S = 0.020  # issue 4: bench frames missing for 20 ms → safe state
# what an admin may set a bench's link timeout to: two periods at 1 kHz, up to the bench's own
# drive watchdog (50 ms): waiting longer than the drive would add nothing but danger
LINK_TIMEOUT_RANGE_S = (0.002, 0.05)

CLOCKS: tuple[Clock, ...] = ("lockstep", "realtime")
PACES: tuple[Pace, ...] = ("realtime", "max")
SEED_MAX = 2**32 - 1  # TWIN_CLOCK's TwinSeed: 32 bits


@dataclass(frozen=True)
class LoopSettings:
    """What the loop needs besides the plan."""

    vehicle: Vehicle = field(default_factory=Vehicle)
    bench: Bench = field(default_factory=Bench)
    brakes: BrakeSystem = field(default_factory=BrakeSystem)
    variant: Variant = "d"
    axle: AxleLayout = "rigid"
    period_s: float = 0.001  # issue 4: 1 ms by default, 100 µs to 10 ms allowed
    link_timeout_s: float = LINK_TIMEOUT_S
    limits: tuple[Limit, ...] | None = None  # None: default_limits(bench)
    # issue 11: the twin steps with the worker by default; a real bench is always realtime
    clock: Clock = "lockstep"
    pace: Pace = "realtime"  # lockstep only: live runs look real; "max" as fast as the link
    seed: int = 0  # the twin's sensor noise in a lockstep run (and a dry run)
    # the twin's own hardware in a lockstep run (and a dry run); a real bench is what it is
    twin: TwinTruth = field(default_factory=TwinTruth)
    # issue 18: (Measurements field, gain, offset) of each of the bench's calibrated sensors
    calibration: tuple[tuple[str, float, float], ...] = ()

    def __post_init__(self) -> None:
        if self.clock not in CLOCKS:
            raise ParameterError("clock", f"one of {', '.join(CLOCKS)}", self.clock)
        if self.pace not in PACES:
            raise ParameterError("pace", f"one of {', '.join(PACES)}", self.pace)
        if not (isinstance(self.seed, int) and 0 <= self.seed <= SEED_MAX):
            raise ParameterError("seed", f"a whole number in [0, {SEED_MAX}]", self.seed)
        if not (isinstance(self.period_s, float) and 1e-4 <= self.period_s <= 1e-2):
            raise ParameterError("period_s", "a control period in [0.0001, 0.01] s", self.period_s)
        if not (
            isinstance(self.link_timeout_s, float)
            and 2 * self.period_s <= self.link_timeout_s <= 1.0
        ):
            raise ParameterError(
                "link_timeout_s", "a timeout from two periods to 1 s", self.link_timeout_s
            )
