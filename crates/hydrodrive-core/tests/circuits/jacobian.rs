//! The circuit's Jacobian, assembled from each element's partials and its compliance's, against
//! central differences of the whole right-hand side, at states along each shipped circuit's
//! run (every mode its elements reach) and at the end of generated circuits.

use hydrodrive_core::circuit::sim::CircuitSimulation;
use hydrodrive_core::circuit::{Circuit, CircuitMode, SHIPPED_CIRCUITS};
use hydrodrive_core::model::element::{Ctx, Element};
use hydrodrive_core::params::PresetSource;
use hydrodrive_core::solver::OdeSystem;
use std::collections::BTreeSet;

/// The assembled Jacobian at `(t, y)` and central differences' one, as dense rows, and for
/// each column whether the right-hand side is smooth there on the differences' scale.
type Both = (Vec<Vec<f64>>, Vec<Vec<f64>>, Vec<bool>);

fn both(c: &Circuit, mode: &CircuitMode, t: f64, y: &[f64]) -> Both {
    let n = c.states;
    let mut f = vec![0.0; n];
    c.rhs_into(mode, t, y, &mut f);
    let mut assembled = vec![vec![0.0; n]; n];
    c.jacobian_into(mode, t, y, &f, &mut |i, j, v| assembled[i][j] += v);
    // Central differences at steps h, h/2 and h/4, the last two extrapolated (Richardson:
    // fourth order), so that the reference's own error is far below the tolerance even where
    // an orifice's law bends sharply near its laminar region. Where the two extrapolations
    // disagree, a kink of the model (a guard, a floor) lies within the step and the column
    // has no derivative to compare with.
    let mut central = vec![vec![0.0; n]; n];
    let mut smooth = vec![true; n];
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let mut column = |j: usize, h: f64, out: &mut Vec<f64>| {
        let (mut yp, mut ym) = (y.to_vec(), y.to_vec());
        yp[j] += h;
        ym[j] -= h;
        c.rhs_into(mode, t, &yp, &mut fp);
        c.rhs_into(mode, t, &ym, &mut fm);
        for i in 0..n {
            out[i] = (fp[i] - fm[i]) / (yp[j] - ym[j]);
        }
    };
    let (mut d1, mut d2, mut d4) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let scale = <Circuit as OdeSystem<64>>::scale(c);
    for j in 0..n {
        // Pressures (scaled in megapascals) by 1 Pa whatever their size: an orifice's laminar
        // region is a kilopascal wide at any pressure; other states by a millionth of their
        // size.
        let h = if scale[j] >= 1e3 {
            1.0
        } else {
            1e-6 * y[j].abs().max(scale[j])
        };
        column(j, h, &mut d1);
        column(j, 0.5 * h, &mut d2);
        column(j, 0.25 * h, &mut d4);
        for i in 0..n {
            let coarse = (4.0 * d2[i] - d1[i]) / 3.0;
            let fine = (4.0 * d4[i] - d2[i]) / 3.0;
            central[i][j] = fine;
            if (coarse - fine).abs() > 1e-3 * fine.abs().max(coarse.abs()) + 1e-300 {
                smooth[j] = false;
            }
        }
    }
    (assembled, central, smooth)
}

/// Every entry, weighted by its column's scale (what a typical change of that state does), within
/// 1e-5 of its row's largest so weighted: the rows mix units (a flow's rate against pressures
/// and against flows), the weights make them comparable. Columns where the model has a kink
/// within the differences' step are left out; how many is returned.
pub fn agree(c: &Circuit, mode: &CircuitMode, t: f64, y: &[f64], what: &str) -> usize {
    let (a, d, smooth) = both(c, mode, t, y);
    let scale = <Circuit as OdeSystem<64>>::scale(c);
    for (i, (ra, rd)) in a.iter().zip(&d).enumerate() {
        let weighted = |r: &[f64]| {
            r.iter()
                .enumerate()
                .filter(|(j, _)| smooth[*j])
                .fold(0.0_f64, |m, (j, v)| m.max((v * scale[j]).abs()))
        };
        let row = weighted(ra).max(weighted(rd)).max(1e-300);
        for (j, (va, vd)) in ra.iter().zip(rd).enumerate() {
            if !smooth[j] {
                continue;
            }
            assert!(
                ((va - vd) * scale[j]).abs() <= 1e-5 * row,
                "{what} at t = {t}: J[{i}][{j}] = {va:e} assembled, {vd:e} by differences (row's weighted scale {row:e}, column's {:e})",
                scale[j]
            );
        }
    }
    smooth.iter().filter(|s| !**s).count()
}

#[test]
fn the_assembled_jacobian_is_the_right_hand_sides_along_every_shipped_run() {
    for (name, _) in SHIPPED_CIRCUITS {
        let preset = PresetSource::find(name)
            .and_then(|s| s.resolve_circuit(&[]))
            .expect("ships");
        let circuit = Circuit::build(&preset, name).expect("builds");
        let t_end = preset.run_value("t_end_s");
        let mut sim = CircuitSimulation::new(circuit).expect("starts");
        let mut modes = BTreeSet::new();
        for k in 1..=40 {
            let t = t_end * f64::from(k) / 40.0;
            sim.step_to(t).expect("runs");
            let (mode, y) = sim.now();
            modes.insert(mode.0);
            let kinked = agree(sim.circuit(), &mode, sim.t_s(), &y, name);
            assert_eq!(
                kinked, 0,
                "{name} at {t} s: a kink within a difference's step"
            );
        }
        assert!(modes.len() >= 2, "{name} reached one mode only");
    }
}

/// An element kind as it would be without partials of its own: everything its inner one does
/// but `partials` (and `compliance_partials`, left to the default differences).
#[derive(Debug)]
struct WithoutPartials(std::sync::Arc<dyn Element>);

impl Element for WithoutPartials {
    fn states(&self) -> usize {
        self.0.states()
    }
    fn compliance(&self, ctx: &Ctx, mode: u8, p: &[f64], s: &[f64], c: &mut [f64]) {
        self.0.compliance(ctx, mode, p, s, c);
    }
    fn eval(
        &self,
        ctx: &Ctx,
        mode: u8,
        t: f64,
        p: &[f64],
        s: &[f64],
        q: &mut [f64],
        ds: &mut [f64],
    ) {
        self.0.eval(ctx, mode, t, p, s, q, ds);
    }
    fn coupled(&self, row: usize, col: usize) -> bool {
        self.0.coupled(row, col)
    }
}

/// A kind that gives no partials is differenced on its own: the meter-in circuit with every
/// element stripped of its partials gives the analytic Jacobian within the differences' error.
#[test]
fn an_element_without_partials_is_differenced_on_its_own() {
    let preset = PresetSource::find("circuit-meter-in")
        .and_then(|s| s.resolve_circuit(&[]))
        .expect("ships");
    let mut sim = CircuitSimulation::new(Circuit::build(&preset, "meter-in").expect("builds"))
        .expect("starts");
    sim.step_to(1.5).expect("runs");
    let (mode, y) = sim.now();
    let analytic = sim.circuit().clone();
    let mut stripped = analytic.clone();
    for e in &mut stripped.elements {
        e.model = std::sync::Arc::new(WithoutPartials(e.model.clone()));
    }
    let n = analytic.states;
    let mut f = vec![0.0; n];
    analytic.rhs_into(&mode, 1.5, &y, &mut f);
    let jac = |c: &Circuit| {
        let mut j = vec![vec![0.0; n]; n];
        c.jacobian_into(&mode, 1.5, &y, &f, &mut |r, k, v| j[r][k] += v);
        j
    };
    let (a, d) = (jac(&analytic), jac(&stripped));
    let scale = <Circuit as OdeSystem<64>>::scale(&analytic);
    for (ra, rd) in a.iter().zip(&d) {
        let row = ra
            .iter()
            .enumerate()
            .fold(0.0_f64, |m, (j, v)| m.max((v * scale[j]).abs()));
        for (j, (va, vd)) in ra.iter().zip(rd).enumerate() {
            // Forward differences: about √ε of the row, and the laminar regions' curvature.
            assert!(
                ((va - vd) * scale[j]).abs() <= 1e-4 * row,
                "{va:e} against {vd:e}"
            );
        }
    }
    assert_ne!(
        a, d,
        "the differences are not the analytic partials themselves"
    );
}
