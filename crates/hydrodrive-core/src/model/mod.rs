//! The universal model of the drive: the elements joined at one pressure node, eqs. (4)/(5).
//!
//! ```text
//! state y = [p1, ω2, x, v, pc, xp, vp]: line pressure [Pa], motor speed [rad/s], spool travel [m],
//!           spool velocity [m/s]; with a pilot-operated valve also its chamber pressure [Pa] and
//!           the pilot poppet's travel [m] and velocity [m/s] (pilot_valve.rs)
//! dp1/dt = E(p1)/Vc · [Q10(t) − Q11 − Q12 − Q14 − Q20 − Q21 − Q22 − Q24 − Q3 − S·v]
//! Vc     = (V1 + V10)/2 + (V2 + V20)/2 + V3 + Vline
//! dω2/dt = (M2 − Mc(t))/J                 (load.rs: held at rest by a reactive load)
//! dx/dt = v,  m·dv/dt = …                 (relief_valve.rs: seat, overlap, stroke stop)
//! ```
//!
//! The model's code works on the full 7-state vector; the solver gets the drive sized to its
//! valve (`OdeSystem<4>` for the direct valve, whose Jacobian is analytic, `OdeSystem<7>` for
//! the pilot-operated one, whose Jacobian is by differences), so a direct valve costs what a
//! 4-state system costs. A pilot-operated valve
//! (`valve.kind = "pilot"`) adds its chamber and pilot poppet; its main stage is the same spool
//! law seen across p1 − pc, and Q3 in the node is what leaves p1 for the valve (main port plus
//! balancing orifice), while the output q3 is what reaches the tank (main port plus pilot).
//!
//! The outputs (`docs/model.md`) add the two flows the paper plots:
//! q1 = Q10 − Q11 − Q12 − Q14 − (V1 + V10)/(2E)·dp1/dt (pump delivery) and
//! q2 = Q20 + Q21 + Q22 + Q24 + (V2 + V20)/(2E)·dp1/dt (flow into the motor).
//!
//! Discontinuities are the modes of the spool and the shaft (`Mode`), located as events by the
//! solver, and the feed ripple's kinks in time, which are breakpoints. Initial state: all zero,
//! spool seated, shaft at rest (a cold start: the pump is switched on at t = 0).

pub mod accumulator;
pub mod balance;
pub mod check_valve;
pub mod cylinder;
pub mod distributor;
pub mod element;
pub mod feed;
pub mod fluid;
pub mod line;
pub mod load;
pub mod motor;
pub mod pilot_valve;
pub mod pump;
pub mod relief_valve;
pub mod throttle;
pub(crate) mod trig;

use crate::params::units::{CM3, CM3_PER_REV, LITRE_PER_MIN, LPM_PER_MPA, MM, MPA, N_PER_MM};
use crate::params::{LoadKind, Params, ValveKind};
use crate::solver::{MAX_EVENTS, OdeSystem};
use feed::FeedRipple;
use fluid::Fluid;
use load::{Load, ShaftMode};
use motor::Motor;
use nalgebra::{Matrix4, SVector, Vector4};
use pilot_valve::PilotStage;
use pump::Pump;
use relief_valve::{ReliefValve, SpoolMode};

/// How many states the drive has at most.
pub const NSTATE: usize = 7;

/// The state vector `[p1 Pa, ω2 rad/s, x m, v m/s, pc Pa, xp m, vp m/s]`.
pub type State = SVector<f64, NSTATE>;

/// Index of p1 in [`State`].
pub const P1: usize = 0;
/// Index of ω2.
pub const OMEGA2: usize = 1;
/// Index of the spool travel x.
pub const X: usize = 2;
/// Index of the spool velocity v.
pub const V: usize = 3;
/// Index of the pilot chamber pressure pc.
pub const PC: usize = 4;
/// Index of the pilot poppet's travel xp.
pub const XP: usize = 5;
/// Index of the pilot poppet's velocity vp.
pub const VP: usize = 6;

/// The discrete part of the state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mode {
    /// The (main) valve spool.
    pub spool: SpoolMode,
    /// The pilot poppet (stays `Seated` with a direct valve).
    pub pilot: SpoolMode,
    /// The motor shaft: held at rest by a reactive load, or turning.
    pub shaft: ShaftMode,
}

/// The drive, in SI, built from valid [`Params`]. Its elements are public to be read; to change
/// one, build a new drive from changed parameters ([`Drive::from_params`]), since the drive keeps
/// constants worked out from them at construction (the compressed volume and its shares, the
/// spool area, the feed per ripple factor).
#[derive(Clone, Debug, PartialEq)]
pub struct Drive {
    /// The gear pump, eqs. (2)/(4).
    pub pump: Pump,
    /// The planetary motor, eqs. (2)/(4) and (7).
    pub motor: Motor,
    /// The direct valve, or the main stage of a pilot-operated one.
    pub valve: ReliefValve,
    /// The pilot stage of a pilot-operated valve.
    pub pilot: Option<PilotStage>,
    /// The oil with its undissolved air, eq. (10).
    pub fluid: Fluid,
    /// The resistance moment's law, eq. (12), and how it acts on the shaft.
    pub load: Load,
    /// The feed ripple r(t), eq. (11).
    pub feed: FeedRipple,
    /// Line volume Vline + valve cavity V3 [m³].
    pub line_volume_m3: f64,
    /// Suction pressure p0 [Pa gauge].
    pub suction_pa: f64,
    /// Drain pressure p0' [Pa gauge].
    pub drain_pa: f64,
    /// Outlet pressure p2 of the motor and the valve [Pa gauge].
    pub outlet_pa: f64,
    /// Values set from outside (an FMU's importer) in place of the preset's laws.
    pub inputs: Inputs,
    /// What the right-hand side and the outputs read of the parameters, worked out once.
    derived: Derived,
}

/// Constants of the right-hand side and the outputs, taken from the elements once, at
/// construction, rather than at each of the dozen evaluations a step: each is the expression
/// its element's method computes, so the results are the same to the bit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Derived {
    /// The compressed volume Vc [m³].
    node_volume_m3: f64,
    /// The pump's share of it, (V1 + V10)/2 [m³].
    pump_node_volume_m3: f64,
    /// The motor's share of it, (V2 + V20)/2 [m³].
    motor_node_volume_m3: f64,
    /// The (main) spool's area S [m²].
    valve_area_m2: f64,
    /// The geometric feed at ripple factor 1, V1/(2π)·ω1·e [m³/s].
    feed_per_factor_m3_s: f64,
}

impl Derived {
    fn of(d: &Drive) -> Self {
        let pump_node_volume_m3 = d.pump.node_volume_m3();
        let motor_node_volume_m3 = d.motor.node_volume_m3();
        Self {
            node_volume_m3: pump_node_volume_m3 + motor_node_volume_m3 + d.line_volume_m3,
            pump_node_volume_m3,
            motor_node_volume_m3,
            valve_area_m2: d.valve.area_m2(),
            feed_per_factor_m3_s: d.pump.geometric_feed(1.0),
        }
    }
}

/// Inputs that replace a law of the preset while they are set: the load torque in place of
/// eq. (12), the pump's geometric feed in place of V1/(2π)·ω1·e·r(t). `None` follows the law.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inputs {
    /// The resistance moment Mc [N·m] (clamped at ≥ 0, like the law).
    pub load_torque_nm: Option<f64>,
    /// The geometric feed Q10 [m³/s].
    pub feed_m3_s: Option<f64>,
}

/// The drive's time laws at one instant: the pump's geometric feed Q10(t) (eq. 11, or the
/// input) and the resistance moment Mc(t) (eq. 12, or the input), with their rates for the
/// Jacobian's ∂f/∂t. It is everything the right-hand side reads of the time, so the solver
/// evaluates it once per distinct time and hands it to every right-hand side and Jacobian at
/// that time (of a step's seven, five are at its end).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Forcing {
    /// Geometric feed Q10 [m³/s].
    pub feed_m3_s: f64,
    /// dQ10/dt [m³/s²] (zero while the feed is an input).
    pub feed_rate_m3_s2: f64,
    /// Resistance moment Mc [N·m].
    pub load_nm: f64,
    /// dMc/dt [N·m/s] (zero while the load is an input or clamped at 0).
    pub load_rate_nm_s: f64,
}

/// Every output of the model (`docs/model.md`) at one instant, in SI.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Line pressure p1 [Pa].
    pub p1_pa: f64,
    /// Motor torque M2 [N·m].
    pub m2_nm: f64,
    /// Motor speed ω2 [rad/s].
    pub omega2_rad_s: f64,
    /// Pump delivery q1 [m³/s].
    pub q1_m3_s: f64,
    /// Flow into the motor q2 [m³/s].
    pub q2_m3_s: f64,
    /// Valve flow to the tank q3 [m³/s].
    pub q3_m3_s: f64,
    /// Spool travel x [m].
    pub valve_x_m: f64,
    /// Bulk modulus E [Pa].
    pub e_pa: f64,
    /// Resistance moment Mc [N·m].
    pub mc_nm: f64,
}

/// Every flow term of the pressure node [m³/s], and what the node does with them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Flows {
    /// Geometric pump feed Q10 [m³/s].
    pub q10: f64,
    /// Pump leakage to the drain Q11 [m³/s].
    pub q11: f64,
    /// Pump flow-over to the suction Q12 [m³/s].
    pub q12: f64,
    /// Pump compression/deformation flow Q14 [m³/s].
    pub q14: f64,
    /// Geometric motor flow Q20 [m³/s].
    pub q20: f64,
    /// Motor leakage to the case Q21 [m³/s].
    pub q21: f64,
    /// Motor cross-port flow-over Q22 [m³/s].
    pub q22: f64,
    /// Motor compression/deformation flow Q24 [m³/s].
    pub q24: f64,
    /// What leaves the node for the valve: its port, plus a pilot valve's balancing orifice.
    pub q3: f64,
    /// What the valve passes to the tank: its port, plus a pilot valve's pilot flow.
    pub q3_tank: f64,
    /// Volume swept by the spool, S·v.
    pub swept: f64,
    /// Bulk modulus E(p1) the flows were taken at [Pa].
    pub modulus_pa: f64,
    /// Motor torque M2 [N·m].
    pub m2_nm: f64,
    /// Resistance moment Mc [N·m] (NaN under [`Drive::feed_forcing`]).
    pub mc_nm: f64,
}

impl Flows {
    /// What is left to compress the fluid, Q10 − all losses and consumers [m³/s].
    pub fn net(&self) -> f64 {
        self.q10
            - self.q11
            - self.q12
            - self.q14
            - self.q20
            - self.q21
            - self.q22
            - self.q24
            - self.q3
            - self.swept
    }
}

impl Drive {
    /// Converts a preset into SI, each value through the unit its row in the parameter table
    /// names. The parameters must have passed [`Params::validate`].
    pub fn from_params(p: &Params) -> Self {
        let kl = LPM_PER_MPA.to_si(p.circuit.leak_unit_lpm_per_mpa);
        let feed_m3_s = LITRE_PER_MIN.to_si(p.pump.feed_lpm);
        let mut drive = Self {
            pump: Pump {
                displacement_m3_per_rad: feed_m3_s / p.pump.shaft_speed_rad_s,
                shaft_speed_rad_s: p.pump.shaft_speed_rad_s,
                control: p.pump.control,
                c1_m3: CM3.to_si(p.pump.c1_cm3),
                leak_m3_per_s_pa: p.pump.c11 * kl,
                flow_over_m3_per_s_pa: p.pump.c12 * kl,
                inactive_volume_m3: CM3.to_si(p.pump.inactive_volume_cm3),
            },
            motor: Motor {
                displacement_m3_per_rad: CM3_PER_REV.to_si(p.motor.displacement_cm3),
                inactive_volume_m3: CM3.to_si(p.motor.inactive_volume_cm3),
                c2_m3: CM3.to_si(p.motor.c2_cm3),
                leak_m3_per_s_pa: p.motor.c21 * kl,
                flow_over_m3_per_s_pa: p.motor.c22 * kl,
                mech_efficiency: p.motor.mech_efficiency,
                inertia_kg_m2: p.motor.inertia_kg_m2,
            },
            valve: ReliefValve {
                spring_rate_n_per_m: N_PER_MM.to_si(p.valve.spring_rate_n_per_mm),
                preload_m: MM.to_si(p.valve.preload_mm),
                overlap_m: MM.to_si(p.valve.overlap_mm),
                stroke_m: MM.to_si(p.valve.stroke_mm),
                diameter_m: MM.to_si(p.valve.diameter_mm),
                mass_kg: p.valve.mass_kg,
                damping_n_s_per_m: p.valve.damping_n_s_per_m,
                discharge_coeff: p.valve.discharge_coeff,
                flow_force_coeff: p.valve.flow_force_coeff,
            },
            pilot: (p.valve.kind == ValveKind::Pilot).then(|| PilotStage {
                poppet: ReliefValve {
                    spring_rate_n_per_m: N_PER_MM.to_si(p.valve.pilot_spring_rate_n_per_mm),
                    preload_m: MM.to_si(p.valve.pilot_preload_mm),
                    overlap_m: 0.0,
                    stroke_m: MM.to_si(p.valve.pilot_stroke_mm),
                    diameter_m: MM.to_si(p.valve.pilot_seat_diameter_mm),
                    mass_kg: p.valve.pilot_mass_kg,
                    damping_n_s_per_m: p.valve.pilot_damping_n_s_per_m,
                    discharge_coeff: p.valve.discharge_coeff,
                    flow_force_coeff: 0.0,
                },
                orifice_gain: p.valve.orifice_discharge_coeff * std::f64::consts::PI / 4.0
                    * MM.to_si(p.valve.orifice_diameter_mm).powi(2)
                    * (2.0 / p.fluid.density_kg_m3).sqrt(),
                chamber_volume_m3: CM3.to_si(p.valve.pilot_chamber_cm3),
            }),
            fluid: Fluid::from_params(p),
            load: Load {
                kind: p.load.kind,
                torque_nm: p.load.torque_nm,
                rise_time_s: p.load.rise_time_s,
                ripple_nm: p.load.ripple_nm,
                ripple_rad_s: std::f64::consts::TAU * p.load.ripple_hz,
            },
            feed: FeedRipple::new(
                p.feed_ripple.depth,
                p.feed_ripple.omega_rad_s,
                p.feed_ripple.shift_s,
            ),
            line_volume_m3: CM3.to_si(p.circuit.line_volume_cm3 + p.circuit.valve_cavity_cm3),
            suction_pa: MPA.to_si(p.circuit.suction_mpa),
            drain_pa: MPA.to_si(p.circuit.drain_mpa),
            outlet_pa: MPA.to_si(p.circuit.outlet_mpa),
            inputs: Inputs::default(),
            derived: Derived::default(),
        };
        drive.derived = Derived::of(&drive);
        drive
    }

    /// The geometric feed Q10(t) [m³/s]: the input if set, else eq. (11)'s law.
    pub fn feed_m3_s(&self, t_s: f64) -> f64 {
        self.feed_and_rate(t_s).0
    }

    /// The resistance moment Mc(t) [N·m]: the input if set, else eq. (12)'s law.
    pub fn load_torque_nm(&self, t_s: f64) -> f64 {
        self.load_and_rate(t_s).0
    }

    /// The time laws at `t_s` (the inputs where they are set).
    pub fn forcing(&self, t_s: f64) -> Forcing {
        let (feed_m3_s, feed_rate_m3_s2) = self.feed_and_rate(t_s);
        let (load_nm, load_rate_nm_s) = self.load_and_rate(t_s);
        Forcing {
            feed_m3_s,
            feed_rate_m3_s2,
            load_nm,
            load_rate_nm_s,
        }
    }

    /// The feed's part of [`Self::forcing`] alone, for a caller of the flows that reads no load
    /// (the run's books): the load's two fields are NaN, so a reading of them would show.
    pub(crate) fn feed_forcing(&self, t_s: f64) -> Forcing {
        let (feed_m3_s, feed_rate_m3_s2) = self.feed_and_rate(t_s);
        Forcing {
            feed_m3_s,
            feed_rate_m3_s2,
            load_nm: f64::NAN,
            load_rate_nm_s: f64::NAN,
        }
    }

    /// Mc [N·m] and dMc/dt [N·m/s] at `t_s`: the input if set, else eq. (12)'s law.
    fn load_and_rate(&self, t_s: f64) -> (f64, f64) {
        match self.inputs.load_torque_nm {
            Some(m) => (m.max(0.0), 0.0),
            None => self.load.resistance_and_rate(t_s),
        }
    }

    /// Q10 [m³/s] and dQ10/dt [m³/s²] at `t_s`: the input if set, else eq. (11)'s law.
    fn feed_and_rate(&self, t_s: f64) -> (f64, f64) {
        match self.inputs.feed_m3_s {
            Some(q) => (q, 0.0),
            None => {
                let (r, r_t) = self.feed.factor_and_rate(t_s);
                // Pump::geometric_feed, its product of constants taken once.
                let q = self.derived.feed_per_factor_m3_s;
                (q * r, q * r_t)
            }
        }
    }

    /// The next kink of the feed law after `t` (none while the feed is an input).
    fn next_feed_kink(&self, t: f64) -> Option<f64> {
        match self.inputs.feed_m3_s {
            Some(_) => None,
            None => self.feed.next_kink(t),
        }
    }

    /// The compressed volume Vc of the pressure node [m³].
    pub fn node_volume_m3(&self) -> f64 {
        self.derived.node_volume_m3
    }

    /// The cold start: everything at rest, spool (and pilot) seated.
    pub fn initial(&self) -> (Mode, State) {
        (
            Mode {
                spool: SpoolMode::Seated,
                pilot: SpoolMode::Seated,
                shaft: self.load.initial_mode(),
            },
            State::zeros(),
        )
    }

    /// The valve's setting above p2 [Pa]: p_crack of the direct valve, or where a pilot
    /// valve's main port starts to open.
    pub fn valve_setting_pa(&self) -> f64 {
        match &self.pilot {
            None => self.valve.cracking_pressure_pa(),
            Some(ps) => ps.setting_pa(&self.valve),
        }
    }

    /// The pressure difference across the (main) spool: p1 − p2, or p1 − pc behind a pilot.
    fn spool_dp(&self, y: &State) -> f64 {
        match self.pilot {
            None => y[P1] - self.outlet_pa,
            Some(_) => y[P1] - y[PC],
        }
    }

    /// A pilot valve's chamber: dpc/dt [Pa/s], with the orifice and pilot flows [m³/s].
    fn chamber(&self, ps: &PilotStage, mode: Mode, y: &State) -> (f64, f64, f64) {
        let rho = self.fluid.density_kg_m3;
        let q_o = ps.orifice_flow(y[P1] - y[PC]);
        let q_p = ps.pilot_flow(mode.pilot, y[XP], y[PC] - self.outlet_pa, rho);
        let moving = |m: SpoolMode| matches!(m, SpoolMode::Covered | SpoolMode::Open);
        let main_swept = if moving(mode.spool) {
            self.derived.valve_area_m2 * y[V]
        } else {
            0.0
        };
        let pilot_swept = if moving(mode.pilot) {
            ps.poppet.area_m2() * y[VP]
        } else {
            0.0
        };
        let e = self.fluid.bulk_modulus_pa(y[PC]);
        let rate = e / ps.chamber_volume_m3 * (q_o + main_swept - q_p - pilot_swept);
        (rate, q_o, q_p)
    }

    /// Every flow of the node at `(t, y)` in `mode`.
    pub fn flows(&self, mode: Mode, t_s: f64, y: &State) -> Flows {
        self.flows_at(mode, &self.forcing(t_s), y)
    }

    /// Every flow of the node at state `y` in `mode` under the time laws `at`.
    pub(crate) fn flows_at(&self, mode: Mode, at: &Forcing, y: &State) -> Flows {
        self.flows_at_modulus(mode, at, y, self.fluid.bulk_modulus_pa(y[P1]))
    }

    /// [`Self::flows_at`] for a caller that has E(p1) already (`e`), which saves the one
    /// transcendental evaluation in the node's flows.
    fn flows_at_modulus(&self, mode: Mode, at: &Forcing, y: &State, e: f64) -> Flows {
        let (p1, omega2, x, v) = (y[P1], y[OMEGA2], y[X], y[V]);
        let dp = p1 - self.outlet_pa;
        let h = self.valve.opening_m(mode.spool, x);
        let moving = matches!(mode.spool, SpoolMode::Covered | SpoolMode::Open);
        let q3_port = self.valve.flow(h, dp, self.fluid.density_kg_m3);
        let (q_orifice, q_pilot) = match &self.pilot {
            None => (0.0, 0.0),
            Some(ps) => {
                let (_, q_o, q_p) = self.chamber(ps, mode, y);
                (q_o, q_p)
            }
        };
        Flows {
            q10: at.feed_m3_s,
            q11: self.pump.leakage(p1, self.drain_pa),
            q12: self.pump.flow_over(p1, self.suction_pa),
            q14: self.pump.compression_flow(dp, e),
            q20: self.motor.geometric_flow(omega2),
            q21: self.motor.leakage(p1, self.drain_pa),
            q22: self.motor.flow_over(dp),
            q24: self.motor.compression_flow(omega2, dp, e),
            q3: q3_port + q_orifice,
            q3_tank: q3_port + q_pilot,
            swept: if moving {
                self.derived.valve_area_m2 * v
            } else {
                0.0
            },
            modulus_pa: e,
            m2_nm: self.motor.torque(dp),
            mc_nm: at.load_nm,
        }
    }

    /// dp1/dt from the node's flows [Pa/s].
    fn pressure_rate(&self, f: &Flows) -> f64 {
        f.modulus_pa / self.node_volume_m3() * f.net()
    }

    /// The outputs at `(t, y)` in `mode`.
    pub fn outputs(&self, mode: Mode, t_s: f64, y: &State) -> Outputs {
        self.outputs_from(&self.flows(mode, t_s, y), y)
    }

    /// The outputs from the node's flows `f` at state `y` (what [`Self::outputs`] computes,
    /// for a caller that has the flows already).
    pub(crate) fn outputs_from(&self, f: &Flows, y: &State) -> Outputs {
        // A half-volume's compression flow V/E·dp1/dt is its share V/Vc of the node's net
        // flow (dp1/dt = E/Vc·net): E cancels.
        let net_per_m3 = f.net() / self.node_volume_m3();
        Outputs {
            p1_pa: y[P1],
            m2_nm: f.m2_nm,
            omega2_rad_s: y[OMEGA2],
            q1_m3_s: f.q10 - f.q11 - f.q12 - f.q14 - self.derived.pump_node_volume_m3 * net_per_m3,
            q2_m3_s: f.q20 + f.q21 + f.q22 + f.q24 + self.derived.motor_node_volume_m3 * net_per_m3,
            q3_m3_s: f.q3_tank,
            valve_x_m: y[X],
            e_pa: f.modulus_pa,
            mc_nm: f.mc_nm,
        }
    }

    /// Power lost in the leakages and flow-overs of pump and motor at line pressure `p1` [W]:
    /// (p1 − p0')(Q11 + Q21) + (p1 − p0)·Q12 + (p1 − p2)·Q22.
    pub fn leakage_power_w(&self, p1_pa: f64) -> f64 {
        let (pm, m) = (&self.pump, &self.motor);
        (p1_pa - self.drain_pa)
            * (pm.leakage(p1_pa, self.drain_pa) + m.leakage(p1_pa, self.drain_pa))
            + (p1_pa - self.suction_pa) * pm.flow_over(p1_pa, self.suction_pa)
            + (p1_pa - self.outlet_pa) * m.flow_over(p1_pa - self.outlet_pa)
    }

    /// A scale for each state: the absolute tolerance is `rtol` times this.
    pub(crate) fn state_scale(&self) -> State {
        let p_scale = self.valve_setting_pa().max(1e6);
        let pilot_stroke = self.pilot.map_or(1.0, |ps| ps.poppet.stroke_m);
        State::from_column_slice(&[
            p_scale * 0.01,
            1.0,
            self.valve.stroke_m * 0.01,
            self.valve.stroke_m,
            p_scale * 0.01,
            pilot_stroke * 0.01,
            pilot_stroke,
        ])
    }
}

/// The model on the full state, shared by both sizes the solver sees.
impl Drive {
    /// dy/dt on the full state under the time laws `at` (zero in the pilot states with a
    /// direct valve).
    pub(crate) fn rhs_full(&self, mode: Mode, at: &Forcing, y: &State) -> State {
        let f = self.flows_at(mode, at, y);
        let (dx, dv) = self.valve.motion(mode.spool, y[X], y[V], self.spool_dp(y));
        let domega = self
            .load
            .acceleration(mode.shaft, self.motor.inertia_kg_m2, f.m2_nm, f.mc_nm);
        let mut dy = State::zeros();
        dy[P1] = self.pressure_rate(&f);
        dy[OMEGA2] = domega;
        dy[X] = dx;
        dy[V] = dv;
        if let Some(ps) = &self.pilot {
            let (dpc, _, _) = self.chamber(ps, mode, y);
            let (dxp, dvp) = ps
                .poppet
                .motion(mode.pilot, y[XP], y[VP], y[PC] - self.outlet_pa);
            dy[PC] = dpc;
            dy[XP] = dxp;
            dy[VP] = dvp;
        }
        dy
    }

    /// The analytic Jacobian ∂f/∂y and ∂f/∂t of the direct valve's four states under the time
    /// laws `at`.
    pub(crate) fn jacobian_direct(
        &self,
        mode: Mode,
        at: &Forcing,
        y: &State,
    ) -> (Matrix4<f64>, Vector4<f64>) {
        let (p1, omega2, x) = (y[P1], y[OMEGA2], y[X]);
        let dp = p1 - self.outlet_pa;
        let (e, e_p) = self.fluid.bulk_modulus_and_slope(p1);
        let f = self.flows_at_modulus(mode, at, y, e);
        let net = f.net();
        let vc = self.node_volume_m3();
        let h = self.valve.opening_m(mode.spool, x);
        let (_, q3_h, q3_dp) = self.valve.flow_and_slopes(h, dp, self.fluid.density_kg_m3);
        let flowing = matches!(mode.spool, SpoolMode::Open | SpoolMode::AtStop);
        let moving = matches!(mode.spool, SpoolMode::Covered | SpoolMode::Open);
        let (pm, mm) = (&self.pump, &self.motor);
        // ∂(net flow)/∂p1, ∂/∂ω2, ∂/∂x, ∂/∂v.
        let compress_p = |c_m3: f64, speed: f64| c_m3 * speed * (1.0 / e - dp * e_p / (e * e));
        let net_p = -pm.leak_m3_per_s_pa
            - pm.flow_over_m3_per_s_pa
            - mm.leak_m3_per_s_pa
            - mm.flow_over_m3_per_s_pa
            - compress_p(pm.c1_m3, pm.shaft_speed_rad_s)
            - compress_p(mm.c2_m3, omega2.abs())
            - q3_dp;
        let net_w = -mm.displacement_m3_per_rad - mm.c2_m3 * omega2.signum() * dp / e;
        let net_x = if flowing { -q3_h } else { 0.0 };
        let net_v = if moving {
            -self.derived.valve_area_m2
        } else {
            0.0
        };
        let k = e / vc;
        let mut jac = Matrix4::zeros();
        jac[(0, 0)] = e_p / vc * net + k * net_p;
        jac[(0, 1)] = k * net_w;
        jac[(0, 2)] = k * net_x;
        jac[(0, 3)] = k * net_v;
        let turning = mode.shaft == ShaftMode::Turning;
        if turning {
            jac[(1, 0)] = mm.displacement_m3_per_rad * mm.mech_efficiency / mm.inertia_kg_m2;
        }
        if moving {
            let (a_dp, a_x, a_v) = self.valve.acceleration_slopes(mode.spool, x, dp);
            jac[(2, 3)] = 1.0;
            jac[(3, 0)] = a_dp;
            jac[(3, 2)] = a_x;
            jac[(3, 3)] = a_v;
        }
        let omega_t = if turning {
            -at.load_rate_nm_s / mm.inertia_kg_m2
        } else {
            0.0
        };
        (jac, Vector4::new(k * at.feed_rate_m3_s2, omega_t, 0.0, 0.0))
    }

    /// The event functions of the mode on the full state.
    fn events_full(&self, mode: Mode, t: f64, y: &State, g: &mut [f64; MAX_EVENTS]) -> usize {
        let dp = y[P1] - self.outlet_pa;
        let mut n = self
            .valve
            .events(mode.spool, y[X], self.spool_dp(y), &mut g[..]);
        if let Some(ps) = &self.pilot {
            n += ps
                .poppet
                .events(mode.pilot, y[XP], y[PC] - self.outlet_pa, &mut g[n..]);
        }
        if self.load.kind == LoadKind::Reactive {
            let m2 = self.motor.torque(dp);
            let mc = || self.load_torque_nm(t);
            if let Some(gs) = self.load.event(mode.shaft, y[OMEGA2], m2, mc) {
                g[n] = gs;
                return n + 1;
            }
        }
        n
    }

    /// Handles event `index` on the full state.
    fn on_event_full(&self, index: usize, mode: &mut Mode, y: &mut State) {
        let count = |m: SpoolMode| match m {
            SpoolMode::Seated | SpoolMode::AtStop => 1,
            SpoolMode::Covered | SpoolMode::Open => 2,
        };
        let n_valve = count(mode.spool);
        let n_pilot = if self.pilot.is_some() {
            count(mode.pilot)
        } else {
            0
        };
        if index < n_valve {
            let (mut x, mut v) = (y[X], y[V]);
            self.valve.on_event(index, &mut mode.spool, &mut x, &mut v);
            y[X] = x;
            y[V] = v;
        } else if index < n_valve + n_pilot {
            if let Some(ps) = &self.pilot {
                let (mut x, mut v) = (y[XP], y[VP]);
                ps.poppet
                    .on_event(index - n_valve, &mut mode.pilot, &mut x, &mut v);
                y[XP] = x;
                y[VP] = v;
            }
        } else {
            let mut omega = y[OMEGA2];
            self.load.on_event(&mut mode.shaft, &mut omega);
            y[OMEGA2] = omega;
        }
    }
}

/// The full state from the first `N` components (the rest zero).
pub fn pad<const N: usize>(y: &SVector<f64, N>) -> State {
    let mut full = State::zeros();
    for i in 0..N.min(NSTATE) {
        full[i] = y[i];
    }
    full
}

/// The first `N` components of the full state.
pub fn shrink<const N: usize>(full: &State) -> SVector<f64, N> {
    let mut y = SVector::<f64, N>::zeros();
    for i in 0..N.min(NSTATE) {
        y[i] = full[i];
    }
    y
}

/// The drive with a direct valve, as the solver sees it: four states, analytic Jacobian.
impl OdeSystem<4> for Drive {
    type Mode = Mode;
    type Forcing = Forcing;

    fn forcing(&self, t: f64) -> Forcing {
        Drive::forcing(self, t)
    }

    fn rhs(&self, mode: Mode, at: &Forcing, y: &Vector4<f64>) -> Vector4<f64> {
        shrink(&self.rhs_full(mode, at, &pad(y)))
    }

    fn jacobian(
        &self,
        mode: Mode,
        at: &Forcing,
        y: &Vector4<f64>,
        _f: &Vector4<f64>,
        jac: &mut Matrix4<f64>,
        f_t: &mut Vector4<f64>,
    ) -> bool {
        debug_assert!(self.pilot.is_none(), "a pilot valve needs all seven states");
        (*jac, *f_t) = self.jacobian_direct(mode, at, &pad(y));
        true
    }

    fn scale(&self) -> Vector4<f64> {
        shrink(&self.state_scale())
    }

    fn events(&self, mode: Mode, t: f64, y: &Vector4<f64>, g: &mut [f64; MAX_EVENTS]) -> usize {
        self.events_full(mode, t, &pad(y), g)
    }

    fn on_event(&self, index: usize, mode: &mut Mode, _t: f64, y: &mut Vector4<f64>) {
        let mut full = pad(y);
        self.on_event_full(index, mode, &mut full);
        *y = shrink(&full);
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.next_feed_kink(t)
    }
}

/// The drive with a pilot-operated valve: all seven states; the Jacobian by differences.
impl OdeSystem<NSTATE> for Drive {
    type Mode = Mode;
    type Forcing = Forcing;

    fn forcing(&self, t: f64) -> Forcing {
        Drive::forcing(self, t)
    }

    fn rhs(&self, mode: Mode, at: &Forcing, y: &State) -> State {
        self.rhs_full(mode, at, y)
    }

    fn scale(&self) -> State {
        self.state_scale()
    }

    fn events(&self, mode: Mode, t: f64, y: &State, g: &mut [f64; MAX_EVENTS]) -> usize {
        self.events_full(mode, t, y, g)
    }

    fn on_event(&self, index: usize, mode: &mut Mode, _t: f64, y: &mut State) {
        self.on_event_full(index, mode, y);
    }

    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.next_feed_kink(t)
    }
}

/// What of the drive's parameters needs the drive's model: here, so that `params` depends on
/// nothing above it.
impl Params {
    /// Legal combinations whose outcome a user may not expect, in plain words.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let crack_mpa = self.cracking_pressure_mpa();
        let load_mpa = self.load_pressure_mpa();
        if crack_mpa <= load_mpa {
            out.push(format!(
                "the valve cracks at {crack_mpa:.1} MPa, below the {load_mpa:.1} MPa the load needs: the relief valve takes the pump's flow and the motor never reaches its speed"
            ));
        }
        out
    }

    /// The valve's setting [MPa gauge]: for the direct valve p_crack = Cs·(x0 + xz)/S; for the
    /// pilot valve the inlet pressure at which its main port starts to open with the pilot
    /// just cracked, kp·x0p/Ap + km·(x0m + xzm)/Am (`model/pilot_valve.rs`). Both above p2.
    pub fn cracking_pressure_mpa(&self) -> f64 {
        Drive::from_params(self).valve_setting_pa() * 1e-6 + self.circuit.outlet_mpa
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    /// The analytic Jacobian and ∂f/∂t against central differences, in every spool mode and
    /// both shaft modes, at states the start-up passes through (ω2 ≠ 0: Q24 has a kink in |ω2|).
    #[test]
    fn analytic_jacobian_matches_differences() {
        let mut p = Params::shipped("paper-160-operating")
            .expect("ships")
            .expect("valid");
        p.valve.flow_force_coeff = 0.4;
        let drive = Drive::from_params(&p);
        let states = [
            Vector4::new(3e6, 0.5, 0.0, 0.0),
            Vector4::new(20e6, 5.0, 2e-3, 0.3),
            Vector4::new(60e6, 10.0, 7e-3, -0.2),
            Vector4::new(80e6, 12.0, 12e-3, 0.0),
        ];
        let rhs =
            |mode, t, y: &Vector4<f64>| OdeSystem::<4>::rhs(&drive, mode, &drive.forcing(t), y);
        let spools = [
            SpoolMode::Seated,
            SpoolMode::Covered,
            SpoolMode::Open,
            SpoolMode::AtStop,
        ];
        for (y, spool) in states.iter().zip(spools) {
            for shaft in [ShaftMode::Stuck, ShaftMode::Turning] {
                let mode = Mode {
                    spool,
                    pilot: SpoolMode::Seated,
                    shaft,
                };
                let t = 0.0123;
                let at = drive.forcing(t);
                let f = OdeSystem::<4>::rhs(&drive, mode, &at, y);
                let (mut jac, mut f_t) = (Matrix4::zeros(), Vector4::zeros());
                assert!(OdeSystem::<4>::jacobian(
                    &drive, mode, &at, y, &f, &mut jac, &mut f_t
                ));
                let scale = [1e3, 1e-4, 1e-8, 1e-6];
                for j in 0..4 {
                    let mut yp = *y;
                    let mut ym = *y;
                    yp[j] += scale[j];
                    ym[j] -= scale[j];
                    let col = (rhs(mode, t, &yp) - rhs(mode, t, &ym)) / (2.0 * scale[j]);
                    for i in 0..4 {
                        let tol = 1e-5 * col[i].abs().max(jac[(i, j)].abs()) + 1e-9;
                        assert!(
                            (jac[(i, j)] - col[i]).abs() <= tol,
                            "{mode:?} J[{i},{j}] = {} vs {}",
                            jac[(i, j)],
                            col[i]
                        );
                    }
                }
                let dt = 1e-8;
                let ft = (rhs(mode, t + dt, y) - rhs(mode, t - dt, y)) / (2.0 * dt);
                for i in 0..4 {
                    assert!(
                        (f_t[i] - ft[i]).abs() <= 1e-4 * ft[i].abs() + 1e-6,
                        "{mode:?} f_t[{i}] = {} vs {}",
                        f_t[i],
                        ft[i]
                    );
                }
            }
        }
    }
}
