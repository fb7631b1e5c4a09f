"""Time-domain passivity of the delayed channel: an observer and a controller at each of its two ports (TDPA).

The form is the one for delayed channels of Ryu, Artigas and Preusche (2010, Mechatronics 20), after
Hannaford and Ryu (2002): the energy of each port is split into what enters and what leaves the channel, both
non-decreasing; each side sends its input energy along with its data, so it arrives with the channel's delay;
the channel is passive as long as no port has put out more than the other port had put in (and was known to
have put in, so the delay needs no model). Per sample k at port j (m the master, s the slave; the other port
is -j)::

    P_j(k)      = power into the channel at port j
    E_in_j(k)   = E_in_j(k-1)  + dt max(P_j(k), 0)
    E_out_j(k)  = E_out_j(k-1) + dt max(-P_j(k), 0)
    W_j(k)      = E_in_-j(k - d) - E_out_j(k) + E_diss_j(k-1)          (the observer)

and when W_j(k) < 0 the controller dissipates exactly -W_j(k) at port j, so that W_j(k) = 0 afterwards:

- master port, impedance type (the master renders a force): F <- F - beta v_m, beta = -W_m / (dt |v_m|^2);
- slave port, admittance type (the slave is commanded a motion): v_sd <- v_sd + alpha f, alpha = -W_s / (dt |f|^2),

and E_diss_j(k) = E_diss_j(k-1) + dt beta |v_m|^2 (resp. dt alpha |f|^2). The per-sample algorithm is that of a
public C++ implementation (the "Controller-in-Cloud" TDPA header by F. Jakob, Munich Institute of Robotics
and System Intelligence, TU Munich: the same observer, the impedance-type controller, a flow threshold below which it does not act);
the admittance-type controller at the slave is its dual, the architecture's causality (position forward,
force back) being that of Ryu, Artigas and Preusche. The texts of both papers were not available
(docs/teleoperation.md says what was checked, and how).

Ports and units (phantom_pin.teleoperation): the master port is the master's tool point, force F_fb [N] in
{s} and velocity v_m = the backward difference of the tool point as the encoders see it; power into the
channel P_m = -F_fb . v_m (the master moving against the rendered force pushes energy in). The slave port is
the slave's commanded point, velocity v_sd = the backward difference of the received target and force F_env
[N] in the slave's base frame; P_s = (s_f / s) F_env . v_sd: the slave's power times the mapping's power scaling
s_f / s, so that both ports are in the master's joules and the channel without delay is lossless (P_m = -P_s:
F_fb = s_f R^T F_env, v_sd = s R v_m). Every energy here is in the master's joules; multiply the slave's by
s / s_f for the slave's own.
"""

from __future__ import annotations

from ..errors import TeleopError

__all__ = ["PASSIVITY_METHODS", "PassivityPort", "MIN_SPEED", "MIN_FORCE", "check_passivity"]

#: The values of ``run_teleoperation(passivity=...)``: none, or the time-domain passivity approach.
PASSIVITY_METHODS = (None, "tdpa")
#: Smallest master speed [m/s] at which the impedance-type controller acts (below it, a damper would need an
#: unbounded coefficient; the deficit waits for the next sample that moves). The encoders' backward difference
#: is zero or at least one count per sample (about 0.02 m/s at the tool point), so any value below that is the same.
MIN_SPEED = 1e-3
#: Smallest force [N] at which the admittance-type controller acts (master newtons, s_f |F_env|).
MIN_FORCE = 1e-3


def check_passivity(passivity, name: str = "passivity") -> str | None:
    """``passivity`` checked against :data:`PASSIVITY_METHODS` (TeleopError naming ``name`` otherwise)."""
    if passivity is None or (isinstance(passivity, str) and passivity in PASSIVITY_METHODS):
        return passivity
    raise TeleopError(f"{name} must be None or 'tdpa', got {passivity!r}")


class PassivityPort:
    """Passivity observer and controller of one port of the channel (module docstring), ``dt`` [s].

    Energies [J], all non-decreasing: ``energy_in`` (what entered the channel here), ``energy_out`` (what left
    it here), ``dissipated`` (what the controller took out here); ``observed`` is the last W_j(k), after the
    controller acted (negative only when it could not act: flow or effort below the threshold).
    """

    def __init__(self, dt: float) -> None:
        self.dt = float(dt)
        self.energy_in = 0.0
        self.energy_out = 0.0
        self.dissipated = 0.0
        self.observed = 0.0

    def observe(self, power: float) -> None:
        """Account the power into the channel at this port over one sample [W] (step 1 of a sample)."""
        if power > 0.0:
            self.energy_in += self.dt * power
        else:
            self.energy_out -= self.dt * power

    def control(self, remote_energy_in: float, norm2: float, threshold2: float) -> float:
        """The observer with the other port's delayed input energy [J], then the controller (step 2).

        ``norm2`` is |v_m|^2 (impedance type) or |f|^2 (admittance type) of the port's modified variable's
        partner; returns the coefficient (beta or alpha, >= 0) that dissipates the deficit in this sample, 0 if
        there is none or ``norm2`` is not above ``threshold2``."""
        w = remote_energy_in - self.energy_out + self.dissipated
        coefficient = 0.0
        if w < 0.0 and norm2 > threshold2:
            coefficient = -w / (self.dt * norm2)
            self.dissipated += self.dt * coefficient * norm2
            w = remote_energy_in - self.energy_out + self.dissipated
        self.observed = w
        return coefficient
