//! Seeing why: the drive linearised at its operating point (eigenvalues, the hydraulic natural
//! frequency and its damping) and the spectrum of the steady running.
//!
//! ```text
//! dy/dt ≈ J·(y − y*)        J = ∂f/∂y at the state y* the run ended in (mode held)
//! λ = −ζ·ωn ± i·ωn·sqrt(1 − ζ²)   the complex pair with the largest |Im λ|: the line's fluid
//!                                  spring against the motor's inertia
//! loss-free check:  ωn² = (E/Vc)·D²·ηm/J,   D = V2/2π
//! ```
//!
//! The spectrum is the amplitude spectrum of the mean-removed signal over the summary's steady
//! window, Hann-windowed and scaled so a sinusoid of amplitude A shows a peak of about A; its
//! resolution is 1/(window length). The feed ripple's fundamental is Ωf/π (the rectified sines
//! repeat every π/Ωf), the load ripple's ΩL/2π.

use crate::model::{Drive, Mode, NSTATE, State};
use crate::sim::Simulation;
use crate::trace::Trace;
use nalgebra::DMatrix;
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;

/// The drive's modes at one state.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Linearisation {
    /// Time of the state linearised about [s].
    pub at_s: f64,
    /// Every eigenvalue of J, `[re, im]` [1/s].
    pub eigenvalues: Vec<[f64; 2]>,
    /// Undamped natural frequency ωn/2π of the oscillating pair [Hz], if there is one.
    pub natural_frequency_hz: Option<f64>,
    /// Its damping ratio ζ.
    pub damping_ratio: Option<f64>,
}

/// J = ∂f/∂y of the drive at `(t, y)` in `mode`, over the states it uses (4 or 7).
pub fn jacobian(drive: &Drive, mode: Mode, t: f64, y: &State) -> DMatrix<f64> {
    let at = drive.forcing(t);
    if drive.pilot.is_none() {
        let (j, _) = drive.jacobian_direct(mode, &at, y);
        return DMatrix::from_fn(4, 4, |r, c| j[(r, c)]);
    }
    let scale = drive.state_scale();
    DMatrix::from_fn(NSTATE, NSTATE, |r, c| {
        let h = 1e-6 * y[c].abs().max(scale[c]);
        let (mut yp, mut ym) = (*y, *y);
        yp[c] += h;
        ym[c] -= h;
        (drive.rhs_full(mode, &at, &yp)[r] - drive.rhs_full(mode, &at, &ym)[r]) / (2.0 * h)
    })
}

/// Eigenvalues and the hydraulic mode of the drive at `(t, y)` in `mode`.
pub fn linearise(drive: &Drive, mode: Mode, t: f64, y: &State) -> Linearisation {
    let j = jacobian(drive, mode, t, y);
    let eig = j.complex_eigenvalues();
    let eigenvalues: Vec<[f64; 2]> = eig.iter().map(|l| [l.re, l.im]).collect();
    let pair = eig
        .iter()
        .filter(|l| l.im > 0.0)
        .max_by(|a, b| a.im.total_cmp(&b.im));
    let (natural_frequency_hz, damping_ratio) = match pair {
        Some(l) => {
            let wn = l.norm();
            (Some(wn / std::f64::consts::TAU), Some(-l.re / wn))
        }
        None => (None, None),
    };
    Linearisation {
        at_s: t,
        eigenvalues,
        natural_frequency_hz,
        damping_ratio,
    }
}

/// The drive linearised where the simulation stands now.
pub fn linearise_now(sim: &Simulation) -> Linearisation {
    linearise(sim.drive(), sim.mode(), sim.t_s(), &sim.state())
}

/// An amplitude spectrum.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Spectrum {
    /// Bin frequencies [Hz].
    pub frequency_hz: Vec<f64>,
    /// Amplitude per bin, in the signal's unit.
    pub amplitude: Vec<f64>,
}

impl Spectrum {
    /// Of `values` sampled every `dt_s`: mean removed, Hann window, one-sided, scaled to
    /// amplitude (a sinusoid of amplitude A peaks at about A).
    pub fn of(values: &[f64], dt_s: f64) -> Self {
        let n = values.len();
        if n < 4 || dt_s <= 0.0 {
            return Self::default();
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let hann = |i: usize| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / (n - 1) as f64).cos();
        let gain: f64 = (0..n).map(hann).sum();
        let mut buf: Vec<Complex<f64>> = values
            .iter()
            .enumerate()
            .map(|(i, v)| Complex::new((v - mean) * hann(i), 0.0))
            .collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        let bins = n / 2 + 1;
        let df = 1.0 / (n as f64 * dt_s);
        Self {
            frequency_hz: (0..bins).map(|k| k as f64 * df).collect(),
            amplitude: buf[..bins].iter().map(|c| 2.0 * c.norm() / gain).collect(),
        }
    }

    /// The frequency of the highest bin above `min_hz` [Hz].
    pub fn peak_hz(&self, min_hz: f64) -> Option<f64> {
        self.peak(min_hz).map(|(f, _)| f)
    }

    /// The highest bin above `min_hz`: its frequency [Hz] and amplitude (the signal's unit).
    pub fn peak(&self, min_hz: f64) -> Option<(f64, f64)> {
        self.frequency_hz
            .iter()
            .zip(&self.amplitude)
            .filter(|(f, _)| **f >= min_hz)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(f, a)| (*f, *a))
    }
}

/// The spectra of steady-state p1 [MPa] and M2 [N·m], with the ripple frequencies to mark.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct SteadySpectra {
    /// Spectrum of p1 over the steady window [MPa].
    pub p1_mpa: Spectrum,
    /// Spectrum of M2 over the steady window [N·m].
    pub m2_nm: Spectrum,
    /// The feed ripple's fundamental Ωf/π [Hz], if the feed ripples.
    pub feed_ripple_hz: Option<f64>,
    /// The load ripple's frequency [Hz], if the load ripples.
    pub load_ripple_hz: Option<f64>,
}

impl SteadySpectra {
    /// The spectra of `sim`'s trace over its steady window.
    pub fn of(sim: &Simulation) -> Self {
        Self::of_trace(sim.trace(), sim.params())
    }

    /// Of a trace sampled at `p.run.sample_interval_s`, over its steady window.
    pub fn of_trace(tr: &Trace, p: &crate::params::Params) -> Self {
        let rows = tr.steady_rows();
        let dt = p.run.sample_interval_s;
        let p1: Vec<f64> = tr.p1_pa[rows.clone()].iter().map(|p| p * 1e-6).collect();
        let m2 = &tr.m2_nm[rows];
        Self {
            p1_mpa: Spectrum::of(&p1, dt),
            m2_nm: Spectrum::of(m2, dt),
            feed_ripple_hz: (p.feed_ripple.depth > 0.0)
                .then(|| p.feed_ripple.omega_rad_s / std::f64::consts::PI),
            load_ripple_hz: (p.load.ripple_nm > 0.0).then_some(p.load.ripple_hz),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sinusoid_peaks_at_its_frequency_and_amplitude() {
        let dt = 5e-4;
        let v: Vec<f64> = (0..1000)
            .map(|i| 3.0 + 2.0 * (std::f64::consts::TAU * 40.0 * i as f64 * dt).sin())
            .collect();
        let s = Spectrum::of(&v, dt);
        let peak = s.peak_hz(1.0).expect("a peak");
        assert!((peak - 40.0).abs() <= 2.0, "{peak}");
        let a = s.amplitude.iter().copied().fold(0.0, f64::max);
        assert!((a - 2.0).abs() < 0.1, "amplitude {a}");
    }
}
