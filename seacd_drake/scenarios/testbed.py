"""The testbed scenario (thesis chapters 3-4): the physical prototype.

A 12 V gearmotor under a 5 ms PID on the arm angle drives, through 2° of
slack, a shaft carrying the antagonistic torsion springs and a 160 mm disc
rotor; the arm rides on the springs; a cable-pulled caliper, its lever
moved by a hobby servo, brakes the rotor against the arm. Encoders on the
gearbox output and the arm, read every 5 ms, are all the controllers see.
The arm swings in a horizontal plane (no gravity).

Every constant says where it comes from: *thesis* (given in the thesis; docs/model.md
§5.7, §8.4), *plausible* (a documented value for a part of this kind, not
measured), or *calibrated* (chosen so that the model reproduces the
thesis' measured chapter 4 behaviour; ``examples/calibrate_testbed.py``
prints the residuals of these defaults against it and can refine them).
The thesis gives no gear ratio (its data sheet was wrong), no motor
constants, no spring rate and no arm inertia.

How the calibrated values were found (``examples/calibrate_testbed.py``
prints their residuals over the five seeds): with the gearbox output far
lighter than the arm, the PID on the arm angle makes the motor a velocity
source, and the arm-motor error rings in one closed-loop mode of, about
(massless motor side, ``K = N kt``, ``g`` = volts per degree of duty)::

    omega^2 = k (1 + g kd / K) / Jl
    decay rate = (k R / K^2 - g kp / (K + g kd)) / 2

The thesis' 3-4 oscillations within about 4 s fix a period of about 0.9 s
and a decay time of about 0.95 s (the same loop linearized with the
motor-side inertia kept, slack, saturation and quantization left out:
0.90 s and 0.95 s); the SEA's largest error (about 65°) then fixes ``K`` (it grows
with the motor's no-load speed ``V / K``). Those targets fix only
``k / Jl`` and ``k R``: scaling ``k`` and ``Jl`` up and ``R`` down by one
factor leaves the loop unchanged but for the small motor-side inertias and
the caliper's margin over the spring, so ``k`` is a choice (1.2 N·m/rad)
and ``Jl`` and ``R`` follow from it. The torque constant is kept (only
``N kt`` enters, but for the reflected rotor inertia). The lever exponent
and the full-clamp force set how late the caliper's force builds up during
the servo's 0.2 s slew, hence SEA-CD's largest error; the later it builds,
the more error the clamp holds and the further the motor overtakes the
arm after the release, until the error dips past -6° before the next
clamp holds, which adds 0.2-0.5 s of ringing. The values
are the latest clamp that keeps every seed's SEA-CD ringing under 1.5 s
(0.4 x the SEA's): about 32° against the thesis' 40°. The pad force still
clamps far above the spring and motor torques (8.8 N·m static against at
most 2.1 N·m at stall): the caliper locks the joint, as the thesis
describes.

The improved bench the thesis proposes (future work), as two fields, both
off by default: ``motor_backdrivable = false`` (a self-locking worm stage,
same motor and ratio, forward efficiency ``worm_efficiency``) and
``testbed_damper = mr`` (the chapter 5 MR damper on the arm shaft through a
coil current driver of time constant ``coil_time_constant``, commanded by
the same 5 ms loop; its fields are the mr scenario's names).

Run-to-run variation (``seed``): where the gearbox output starts inside the
free play, the encoders' line phases and the phase of the servo's PWM frame
against the controller's clock: what a restart of the real bench leaves to
chance.
"""

import dataclasses as dc
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from seacd_drake.scenarios.base import Scenario
from seacd_drake.scenarios.config import (
    ConfigError,
    ControlConfig,
    SimulationConfig,
    param,
    register,
)
from seacd_drake.scenarios.faults import TestbedFaultsConfig
from seacd_drake.scenarios.mr import MRF_140CG_MAX_YIELD_STRESS
from seacd_drake.scenarios.testbed_mpc_config import TestbedMpcConfig
from seacd_drake.systems.dampers import CaliperDamper, DamperLaw, MrDamper
from seacd_drake.systems.gearmotor import GearmotorParameters, WormGearParameters
from seacd_drake.systems.motion import PiecewiseLinearMotion, ramp_move


@dc.dataclass
class GearmotorConfig:
    """12 V brushed DC gearmotor (Globe Motors 415A832 on the thesis' bench)."""

    supply_voltage: float = param(
        12.0, "V", "motor board supply (thesis: 12 V gearmotor)", gt=0.0, le=100.0
    )
    armature_resistance: float = param(
        10.47,
        "ohm",
        "armature resistance (calibrated with k: the SEA's decay; "
        "plausible 2-20 ohm for a small 12 V motor: 1.15 A at stall)",
        gt=0.0,
        le=100.0,
    )
    torque_constant: float = param(
        0.0425,
        "N·m/A",
        "torque = back-EMF constant (calibrated; plausible 0.01-0.1 for a 12 V motor)",
        gt=0.0,
        le=1.0,
    )
    rotor_inertia: float = param(
        1.0e-6, "kg·m²", "rotor inertia, motor side (plausible: a 28 mm can motor)", ge=0.0, le=1e-2
    )
    rotor_friction: float = param(
        1.0e-6, "N·m·s/rad", "rotor viscous friction, motor side (plausible)", ge=0.0, le=1e-2
    )
    gear_ratio: float = param(
        44.0,
        "",
        "motor turns per output turn (calibrated: the SEA's largest "
        "error, via the no-load speed 6.4 rad/s; the thesis' data sheet was wrong)",
        gt=0.0,
        le=1e4,
    )
    gear_output_inertia: float = param(
        1.0e-4, "kg·m²", "gearbox output and gears, output side (plausible)", ge=0.0, le=1.0
    )
    gear_coulomb_friction: float = param(
        0.0,
        "N·m",
        "gearbox Coulomb friction at the output (plausible: small, "
        "the thesis' gearmotor was easily back-driven)",
        ge=0.0,
        le=100.0,
    )
    coulomb_speed: float = param(
        0.05, "rad/s", "speed over which the Coulomb friction is smoothed", gt=0.0, le=10.0
    )
    motor_backdrivable: bool = param(
        True,
        "",
        "true: the thesis' back-drivable spur gearbox; false: a self-locking "
        "worm stage of the same ratio (the output holds any load up to "
        "worm_holding_torque while unpowered; SelfLockingGearmotor)",
    )
    worm_efficiency: float = param(
        0.40,
        "",
        "self-locking gear: forward (motor-to-output) mesh efficiency; "
        "< 0.5 is what makes it self-locking (plausible: a single-start worm, lead "
        "3.4 deg, steel on bronze mu = 0.08 gives tan(l)/tan(l + atan(mu)) = 0.42)",
        gt=0.0,
        lt=0.5,
    )
    worm_holding_torque: float = param(
        10.0,
        "N·m",
        "self-locking gear: largest load torque the mesh carries "
        "(plausible for a small worm gearmotor; the bench's runs load it with at most "
        "4.7 N·m); above it the mesh slips",
        gt=0.0,
        le=1e4,
    )

    def worm(self) -> WormGearParameters:
        """The self-locking stage's parameters (used when not back-drivable)."""
        return WormGearParameters(self.worm_efficiency, self.worm_holding_torque)

    def parameters(self) -> GearmotorParameters:
        return GearmotorParameters(
            supply_voltage=self.supply_voltage,
            resistance=self.armature_resistance,
            torque_constant=self.torque_constant,
            rotor_inertia=self.rotor_inertia,
            rotor_viscous=self.rotor_friction,
            gear_ratio=self.gear_ratio,
            output_inertia=self.gear_output_inertia,
            coulomb_friction=self.gear_coulomb_friction,
            coulomb_speed=self.coulomb_speed,
        )


@dc.dataclass
class SlackConfig:
    """Free play between gearbox output and spring shaft (a worn plastic part)."""

    slack_deg: float = param(2.0, "deg", "total free play (thesis: about 2°)", ge=0.0, le=30.0)
    contact_stiffness: float = param(
        50.0, "N·m/rad", "stiffness of the plastic flank in contact (plausible)", gt=0.0, le=1e6
    )
    contact_dissipation: float = param(
        0.05,
        "s/rad",
        "Hunt-Crossley dissipation of the contact (plausible: restitution about 0.9 at 1 rad/s)",
        ge=0.0,
        le=100.0,
    )


@dc.dataclass
class CaliperConfig:
    """The 160 mm rotor and cable-pulled mechanical caliper (Coulomb)."""

    mu_k: float = param(
        0.40, "", "kinetic pad friction (plausible: organic pads on steel)", gt=0.0, le=2.0
    )
    mu_s: float = param(0.50, "", "static pad friction (plausible; > mu_k)", gt=0.0, le=2.0)
    r_eff: float = param(
        0.070,
        "m",
        "friction torque per newton per unit mu: pad radius on the "
        "160 mm rotor, both faces (plausible)",
        gt=0.0,
        le=1.0,
    )
    Fn_max: float = param(
        250.0,
        "N",
        "normal force, fully clamped (calibrated with lever_exponent: "
        "SEA-CD's largest error and ringing; plausible for a cable caliper)",
        ge=0.0,
        le=1e5,
    )

    def law(self) -> CaliperDamper:
        return CaliperDamper(self.mu_k, self.mu_s, self.r_eff, self.Fn_max)


@dc.dataclass
class BenchMrDamperConfig:
    """``testbed_damper = mr``: the rotary MR damper of thesis chapter 5 on the
    arm shaft, its field set by a coil current driver that the bench's 5 ms
    loop commands (the damper command is the yield stress, Pa; the driver's
    output follows it with a first-order lag, :class:`~seacd_drake.systems.coil_driver.CoilDriver`).
    Geometry and fluid: thesis table 5 (LORD MRF-140CG), as in the mr scenario."""

    yield_stress_on: float = param(
        5e3,
        "Pa",
        "yield stress commanded when damping (thesis chapter 5: 5 kPa, "
        "8.3 % of the fluid's 60 kPa; 10.6 N·m of yield torque with the thesis "
        "geometry, against the caliper's 7.0 N·m kinetic)",
        ge=0.0,
        le=MRF_140CG_MAX_YIELD_STRESS,
    )
    R1: float = param(0.020, "m", "inner radius of the shear faces (thesis)", ge=0.0, le=10.0)
    R2: float = param(0.080, "m", "outer radius of the shear faces (thesis)", gt=0.0, le=10.0)
    gap: float = param(0.2e-3, "m", "fluid gap h of each face (thesis)", gt=0.0, le=0.1)
    faces: int = param(2, "", "number of shear faces n (thesis)", gt=0, le=1000)
    eta: float = param(0.280, "Pa·s", "post-yield (plastic) viscosity (thesis)", ge=0.0, le=1e3)
    coil_time_constant: float = param(
        0.010,
        "s",
        "first-order time constant of the coil current driver: the yield "
        "stress follows each 5 ms command as 1 - exp(-t/T) (plausible: a current-mode "
        "driver into a coil of a few ms L/R, plus the fluid's ms response; 0: "
        "follows at the tick)",
        ge=0.0,
        le=1.0,
    )

    def law(self) -> MrDamper:
        return MrDamper(
            R1=self.R1,
            R2=self.R2,
            h=self.gap,
            n=self.faces,
            eta=self.eta,
            yield_stress_max=MRF_140CG_MAX_YIELD_STRESS,
        )


#: ``testbed_damper`` choices: the thesis' servo-pulled caliper, or an MR damper
TESTBED_DAMPERS = ("caliper", "mr")


@dc.dataclass
class ServoConfig:
    """Hitec HS-485HB pulling the caliper lever through a steel cable."""

    servo_travel_deg: float = param(
        60.0, "deg", "travel of the rated slew (thesis: 60° in 0.2 s)", gt=0.0, le=360.0
    )
    servo_travel_time: float = param(
        0.2, "s", "time of the rated travel (thesis: 0.2 s)", gt=0.0, le=10.0
    )
    servo_frame_period: float = param(
        0.02,
        "s",
        "PWM frame: the servo takes a new position once per frame "
        "(standard 50 Hz hobby-servo frame)",
        gt=0.0,
        le=1.0,
    )
    servo_dead_time: float = param(
        0.0, "s", "extra command delay, rounded to whole frames", ge=0.0, le=1.0
    )
    lever_full_deg: float = param(
        60.0,
        "deg",
        "servo travel from just-open to fully clamped (thesis: about 60°)",
        gt=0.0,
        le=360.0,
    )
    lever_exponent: float = param(
        1.75,
        "",
        "progressiveness of the lever-to-force map (calibrated: "
        "SEA-CD's largest error and ringing)",
        gt=0.0,
        le=10.0,
    )

    @property
    def rate(self) -> float:
        """Slew rate, rad/s."""
        return math.radians(self.servo_travel_deg) / self.servo_travel_time


@dc.dataclass
class EncoderConfig:
    """Incremental encoders read by the controller."""

    motor_encoder_deg: float = param(
        0.18, "deg", "resolution at the gearbox output (thesis)", gt=0.0, le=10.0
    )
    arm_encoder_deg: float = param(0.25, "deg", "resolution on the arm (thesis)", gt=0.0, le=10.0)
    encoder_noise_deg: float = param(
        0.0, "deg", "std of seeded Gaussian noise per sample (0: ideal encoders)", ge=0.0, le=10.0
    )


@dc.dataclass
class PidConfig:
    """The test bed's discrete PID on the arm angle (thesis chapter 3)."""

    kp: float = param(2.5, "%/deg", "proportional gain (thesis)", ge=0.0, le=1e4)
    ki: float = param(0.01, "%/(deg·s)", "integral gain (thesis)", ge=0.0, le=1e4)
    kd: float = param(2.0, "%/(deg/s)", "derivative gain (thesis)", ge=0.0, le=1e4)
    control_period: float = param(
        0.005, "s", "PID, damper logic and encoder sampling period (thesis)", gt=0.0, le=1.0
    )
    duty_slew_rate: float = param(
        0.0,
        "%/s",
        "motor board duty acceleration limit (thesis: set, value not given); 0 = none",
        ge=0.0,
        le=1e7,
    )


@dataclass(frozen=True)
class RunVariation:
    """What a restart of the bench leaves to chance (drawn from ``seed``)."""

    #: gearbox output angle inside the free play at the start, rad
    slack_offset: float
    #: encoder line phases, fractions of a line
    motor_encoder_phase: float
    arm_encoder_phase: float
    #: controller tick (mod the ticks per frame) on which the servo's PWM
    #: frames fall: the PC sends the position with a tick
    servo_frame_phase: int
    #: seeds of the encoder noise streams
    motor_noise_seed: int
    arm_noise_seed: int


@dc.dataclass
class StepCommandConfig:
    """The test: a step of the commanded arm angle (the PID's reference)."""

    move_deg: float = param(
        120.0, "deg", "step of the commanded arm angle (thesis)", ge=-3600, le=3600
    )
    move_start: float = param(1.0, "s", "time of the step", ge=0.0)

    def motion(self) -> PiecewiseLinearMotion:
        return ramp_move(math.radians(self.move_deg), self.move_start, 0.0)


def _testbed_simulation() -> SimulationConfig:
    """8 s, 5 ms logging. Accuracy 1e-3 rad (0.06°) is a third of the finest
    encoder line (0.18°): tighter buys nothing the bench could see, and the
    PID's duty jitter keeps exciting the fast shaft/contact mode, so every
    decade of accuracy costs about twice the steps."""
    return SimulationConfig(
        duration=8.0,
        integrator="runge_kutta3",
        accuracy=1e-3,
        max_step=0.005,
        sample_period=0.005,
        metrics_window=4.0,
    )


@register
@dc.dataclass
class TestbedScenario(Scenario):
    """Thesis chapters 3-4: the physical test bed (see module doc)."""

    kind: ClassVar[str] = "testbed"
    Jl: float = param(
        0.1955,
        "kg·m²",
        "arm inertia about the joint (calibrated with k: the SEA's "
        "period; e.g. 0.8 kg at 0.5 m, heavier than a bare plastic arm)",
        gt=0.0,
        le=100.0,
    )
    k: float = param(
        1.2,
        "N·m/rad",
        "net rate of the antagonistic spring pair (chosen: the "
        "calibration fixes k/Jl and k*R, see the module doc; plausible for music wire)",
        gt=0.0,
        le=1e4,
    )
    shaft_inertia: float = param(
        1.0e-3,
        "kg·m²",
        "shaft, spring hubs and 160 mm rotor (plausible: a 120 g rotor, mass near its 70 mm rim)",
        gt=0.0,
        le=10.0,
    )
    shaft_friction: float = param(
        0.0, "N·m·s/rad", "viscous friction of the shaft bearings", ge=0.0, le=100.0
    )
    arm_friction: float = param(
        0.0, "N·m·s/rad", "viscous friction of the arm bearing", ge=0.0, le=100.0
    )
    seed: int = param(0, "", "seed of the run-to-run variation (see RunVariation)", ge=0)
    testbed_damper: str = param(
        "caliper",
        "",
        "caliper: the thesis' servo-pulled rotor caliper; mr: an MR damper "
        "on the arm shaft through a coil current driver (fields R1 ... coil_time_constant)",
        choices=TESTBED_DAMPERS,
    )
    gearmotor: GearmotorConfig = dc.field(default_factory=GearmotorConfig)
    slack: SlackConfig = dc.field(default_factory=SlackConfig)
    caliper: CaliperConfig = dc.field(default_factory=CaliperConfig)
    mr: BenchMrDamperConfig = dc.field(default_factory=BenchMrDamperConfig)
    servo: ServoConfig = dc.field(default_factory=ServoConfig)
    encoders: EncoderConfig = dc.field(default_factory=EncoderConfig)
    pid: PidConfig = dc.field(default_factory=PidConfig)
    move: StepCommandConfig = dc.field(default_factory=StepCommandConfig)
    control: ControlConfig = dc.field(default_factory=ControlConfig)
    simulation: SimulationConfig = dc.field(default_factory=_testbed_simulation)
    faults: TestbedFaultsConfig = dc.field(default_factory=TestbedFaultsConfig)
    mpc: TestbedMpcConfig = dc.field(default_factory=TestbedMpcConfig)

    def damper_law(self) -> DamperLaw:
        return self.mr.law() if self.testbed_damper == "mr" else self.caliper.law()

    def command_range(self) -> tuple[float, float]:
        """(released, damping) commands: the servo's lever angle, rad (caliper),
        or the yield stress, Pa (MR damper: field off, ``yield_stress_on``)."""
        if self.testbed_damper == "mr":
            return (0.0, self.mr.yield_stress_on)
        return (0.0, math.radians(self.servo.lever_full_deg))

    def variation(self) -> RunVariation:
        """The seeded draw of this run (see :class:`RunVariation`)."""
        rng = np.random.default_rng(self.seed)
        half_gap = 0.5 * math.radians(self.slack.slack_deg)
        return RunVariation(
            slack_offset=float(rng.uniform(-half_gap, half_gap)),
            motor_encoder_phase=float(rng.uniform(0.0, 1.0)),
            arm_encoder_phase=float(rng.uniform(0.0, 1.0)),
            servo_frame_phase=int(
                rng.integers(max(1, round(self.servo.servo_frame_period / self.pid.control_period)))
            ),
            motor_noise_seed=int(rng.integers(2**31)),
            arm_noise_seed=int(rng.integers(2**31)),
        )

    def check(self) -> None:
        """Cross-field checks beyond the per-field ranges."""
        if self.caliper.mu_s <= self.caliper.mu_k:
            raise ConfigError(
                f"mu_s = {self.caliper.mu_s:g} is out of range: accepted > mu_k = "
                f"{self.caliper.mu_k:g}"
            )
        if self.testbed_damper == "mr" and self.faults.servo_fault != "none":
            raise ConfigError(
                f"servo_fault = {self.faults.servo_fault!r} is not accepted with "
                "testbed_damper = mr (the MR damper has no servo): accepted none"
            )
        if not self.mr.R2 > self.mr.R1:
            raise ConfigError(
                f"R2 = {self.mr.R2:g} is out of range: accepted > R1 = {self.mr.R1:g} m"
            )
        ticks = self.servo.servo_frame_period / self.pid.control_period
        if not (round(ticks) >= 1 and abs(ticks - round(ticks)) < 1e-9):
            raise ConfigError(
                f"servo_frame_period = {self.servo.servo_frame_period:g} is out of range: "
                f"accepted a whole multiple of control_period = {self.pid.control_period:g} s"
            )
        if self.simulation.duration <= self.move.move_start:
            raise ConfigError(
                f"duration = {self.simulation.duration:g} is out of range: accepted > "
                f"move_start = {self.move.move_start:g} s"
            )
