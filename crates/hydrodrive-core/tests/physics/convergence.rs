//! Tightening the tolerance tenfold moves the peak pressure and t_close by less than the looser
//! tolerance predicts (rtol × the value), for the ideal and the operating case.

use hydrodrive_core::params::PresetSource;
use hydrodrive_core::sim::Simulation;
use hydrodrive_core::summary::Summary;

fn figures(preset: &str, rtol: f64) -> (f64, f64) {
    let sets = vec![
        ("run.rel_tol".to_owned(), rtol.to_string()),
        ("run.sample_interval_s".to_owned(), "0.0001".to_owned()),
    ];
    let p = PresetSource::find(preset)
        .expect("ships")
        .resolve(&sets)
        .expect("valid");
    let sim = Simulation::run(p).expect("runs");
    let s = Summary::of(&sim);
    (s.peak_p1_mpa, s.stages.t_close_s.expect("the valve closes"))
}

#[test]
fn tenfold_tighter_tolerance_moves_peak_and_t_close_less_than_predicted() {
    for preset in ["paper-160-ideal", "paper-630-ideal", "paper-160-operating"] {
        for rtol in [1e-4, 1e-5] {
            let (peak_a, close_a) = figures(preset, rtol);
            let (peak_b, close_b) = figures(preset, rtol / 10.0);
            let d_peak = (peak_a - peak_b).abs();
            let d_close = (close_a - close_b).abs();
            assert!(
                d_peak < rtol * peak_b,
                "{preset} rtol {rtol}: peak moved {d_peak:.3e} MPa of {peak_b:.4}"
            );
            assert!(
                d_close < rtol * close_b,
                "{preset} rtol {rtol}: t_close moved {d_close:.3e} s of {close_b:.5}"
            );
        }
    }
}
