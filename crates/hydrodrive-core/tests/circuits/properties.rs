//! Invariants of circuits generated at random from the library's kinds (each on random nodes,
//! each numeric parameter anywhere on its knob's range): building one either succeeds or is
//! refused with a one-line error; a built one either reaches its end or stops with a typed
//! solver error; nothing panics; every sample is finite; a cylinder's piston stays within its
//! stroke; where a run ends, the assembled Jacobian is the right-hand side's.

use hydrodrive_core::circuit::sim::{CircuitError, CircuitSimulation};
use hydrodrive_core::circuit::{Circuit, CircuitPreset};
use hydrodrive_core::model::element::KINDS;
use proptest::prelude::*;
use std::fmt::Write as _;

/// An element: its kind, the node of each port (an index, or past the nodes: the tank), and a
/// position in [0, 1] on each knob.
type Drawn = (usize, Vec<usize>, Vec<f64>);

fn any_element(nodes: usize) -> impl Strategy<Value = Drawn> {
    (0..KINDS.len()).prop_flat_map(move |k| {
        let kind = KINDS[k];
        (
            Just(k),
            proptest::collection::vec(0..=nodes, kind.ports.len()),
            proptest::collection::vec(0.0..=1.0f64, kind.rows.len()),
        )
    })
}

fn text(nodes: usize, feed: f64, elements: &[Drawn]) -> String {
    let name = |i: usize| {
        if i < nodes {
            format!("n{i}")
        } else {
            "tank".to_owned()
        }
    };
    let mut out = String::from("[run]\nt_end_s = 0.05\nsample_interval_s = 1e-4\n");
    for i in 0..nodes {
        let _ = write!(out, "\n[[node]]\nname = \"n{i}\"\nvolume_l = 0.1\n");
    }
    let _ = write!(
        out,
        "\n[[element]]\nid = \"source\"\nkind = \"pump\"\nin = \"tank\"\nout = \"n0\"\nfeed_lpm = {feed}\n"
    );
    for (i, (k, ports, knobs)) in elements.iter().enumerate() {
        let kind = KINDS[*k];
        let _ = write!(
            out,
            "\n[[element]]\nid = \"e{i}\"\nkind = \"{}\"\n",
            kind.name
        );
        for (port, node) in kind.ports.iter().zip(ports) {
            let _ = writeln!(out, "{port} = \"{}\"", name(*node));
        }
        for (row, at) in kind.rows.iter().zip(knobs) {
            if let Some(knob) = row.knob() {
                let value = knob.min + at * (knob.max - knob.min);
                let _ = writeln!(out, "{} = {value}", row.field());
            }
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    #[test]
    fn random_circuits_build_or_refuse_and_run_or_stop_cleanly(
        (nodes, elements) in (1usize..4).prop_flat_map(|n| (Just(n), proptest::collection::vec(any_element(n), 1..6))),
        feed in 1.0..200.0f64,
    ) {
        let text = text(nodes, feed, &elements);
        let built = CircuitPreset::parse("random.toml", &text)
            .and_then(|p| Circuit::build(&p, "random.toml"));
        let circuit = match built {
            Ok(c) => c,
            Err(e) => {
                prop_assert!(!e.to_string().contains('\n'), "{e}");
                return Ok(());
            }
        };
        let cylinders: Vec<(String, f64)> = circuit
            .elements
            .iter()
            .filter(|e| e.kind.name == "cylinder")
            .map(|e| {
                let spec = circuit.preset.elements.iter().find(|s| s.id == e.id).expect("spec");
                let row = spec.kind.rows.iter().position(|r| r.field() == "stroke_mm").expect("stroke");
                (format!("x_{}_mm", e.id), spec.numbers[row] * 1e-3)
            })
            .collect();
        let mut sim = match CircuitSimulation::new(circuit) {
            Ok(sim) => sim,
            Err(CircuitError::Solver(_)) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        };
        match sim.run_to_end() {
            Ok(()) => {
                // The assembled Jacobian where the run ended, against the right-hand side's.
                let (mode, y) = sim.now();
                super::jacobian::agree(sim.circuit(), &mode, sim.t_s(), &y, &text);
            }
            Err(CircuitError::Solver(_)) => {}
            Err(e) => return Err(TestCaseError::fail(format!("{e}"))),
        }
        let trace = sim.trace();
        for (c, v) in trace.columns.iter().zip(&trace.values) {
            prop_assert!(v.iter().all(|x| x.is_finite()), "{} not finite in\n{text}", c.name);
        }
        for (column, stroke) in &cylinders {
            let x = trace.column(column).expect("a cylinder's column");
            prop_assert!(x.iter().all(|x| *x >= -1e-9 && *x <= stroke + 1e-9), "{column} left its stroke in\n{text}");
        }
    }
}
