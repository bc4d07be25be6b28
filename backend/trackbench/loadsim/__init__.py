"""Load simulation: the bench spindles made to behave like the vehicle's drive wheels.

Pure and step-based: every per-period object (`BenchPlant`, `AxleBench`, `VehicleWheel`,
`CoupledVehicle`, the controllers, `SideLoop`, `AxleLoop`, `IndependentPair`) takes and returns
Python floats and allocates nothing in `step`, so the same objects run offline and in the 1 kHz
real-time loop. No I/O, no CAN, no web.

Sign convention (physics.md §4), kept everywhere in this package: every torque is signed on the
spindle, positive in the direction of rotation; the spindle turns one way, ω ≥ 0; a braking torque
is negative, friction M0 and the resistances R are negative while turning, the loading motor's
T_m has either sign. The spindle balance is J·dω/dt = T + M0 + T_m. The target (vehicle) side is
reflected to the spindle: inertias divided by i_r², ground forces times r/i_r.
docs/load-simulation.md gives each controller's diagram, transfer function and tuning rule.
"""

from trackbench.loadsim.axle import Axle, AxleBench, Shaft
from trackbench.loadsim.axle_loop import AxleLoop
from trackbench.loadsim.controllers import VARIANTS, Controller, Variant, make_controller
from trackbench.loadsim.coupled_vehicle import CoupledVehicle
from trackbench.loadsim.inertia import FlywheelChoice, mixed_inertia_torque, select_flywheels
from trackbench.loadsim.loop import SideLoop
from trackbench.loadsim.pairs import IndependentPair, Pair, make_pair
from trackbench.loadsim.plant import Bench, BenchPlant, Friction, Motor, Sensors
from trackbench.loadsim.runner import (
    AxleRun,
    LoadSimRun,
    RunConfig,
    simulate,
    simulate_axle,
)
from trackbench.loadsim.scenarios import INPUTS, InputName
from trackbench.loadsim.target import VehicleWheel, WheelTarget
from trackbench.loadsim.tuning import Design, design

__all__ = [
    "INPUTS",
    "VARIANTS",
    "Axle",
    "AxleBench",
    "AxleLoop",
    "AxleRun",
    "Bench",
    "BenchPlant",
    "Controller",
    "CoupledVehicle",
    "Design",
    "FlywheelChoice",
    "Friction",
    "IndependentPair",
    "InputName",
    "LoadSimRun",
    "Motor",
    "Pair",
    "RunConfig",
    "Sensors",
    "Shaft",
    "SideLoop",
    "Variant",
    "VehicleWheel",
    "WheelTarget",
    "design",
    "make_controller",
    "make_pair",
    "mixed_inertia_torque",
    "select_flywheels",
    "simulate",
    "simulate_axle",
]
