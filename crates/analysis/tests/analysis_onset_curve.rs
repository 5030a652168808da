//! Onset curves by continuation of the Hopf condition, checked against independent
//! onset solves and against the paper's trends.

use shimmy_analysis::onset_curve::onset_curve;
use shimmy_core::onset::{onset, DEFAULT_SCAN};
use shimmy_core::params::{Parameters, TyreKind};

const LOAD: f64 = 9000.0;

fn params(tyre: TyreKind) -> Parameters {
    Parameters {
        tyre,
        ..Parameters::default()
    }
}

#[test]
fn curve_points_are_the_onsets_of_independent_solves() {
    for tyre in TyreKind::all() {
        let p = params(tyre);
        let c = onset_curve(&p, LOAD, "sigma", (0.15, 0.45), DEFAULT_SCAN, 100).unwrap();
        let pts = &c.curves[0];
        assert!(pts.len() >= 90, "{tyre}: {} points", pts.len());
        for pt in pts.iter().step_by(17) {
            let mut q = p.clone();
            q.sigma = pt.param;
            let h = onset(&q, LOAD, DEFAULT_SCAN).unwrap().unwrap();
            assert!(
                (h.speed - pt.speed).abs() < 1e-6 * h.speed,
                "{tyre} sigma {}: {} vs {}",
                pt.param,
                pt.speed,
                h.speed
            );
            assert!((h.omega - pt.omega).abs() < 1e-6 * h.omega);
        }
        // The points are spread along the whole range, in order.
        assert!(pts.windows(2).all(|w| w[1].param > w[0].param));
        assert!((pts[0].param - 0.15).abs() < 1e-9);
    }
}

/// The paper: larger σ delays the onset for Somieski, the opposite for von Schlippe.
#[test]
fn sigma_trends_of_the_paper() {
    let s = onset_curve(
        &params(TyreKind::SOMIESKI),
        LOAD,
        "sigma",
        (0.2, 0.4),
        DEFAULT_SCAN,
        40,
    )
    .unwrap();
    let c = &s.curves[0];
    assert!(
        c.windows(2).all(|w| w[1].speed > w[0].speed),
        "Somieski rises with sigma"
    );
    let v = onset_curve(
        &params(TyreKind::VON_SCHLIPPE),
        LOAD,
        "sigma",
        (0.2, 0.34),
        DEFAULT_SCAN,
        40,
    )
    .unwrap();
    let c = &v.curves[0];
    assert!(
        c.windows(2).all(|w| w[1].speed < w[0].speed),
        "von Schlippe falls with sigma"
    );
}

/// Where the onset leaves the speed range the gear is unstable (or stable) at every
/// speed: the curve ends on the range edge and the interval is reported.
#[test]
fn where_onset_disappears_is_found() {
    let p = params(TyreKind::VON_SCHLIPPE);
    let c = onset_curve(&p, LOAD, "cvs", (5e5, 2e6), DEFAULT_SCAN, 100).unwrap();
    assert_eq!(c.no_onset.len(), 1, "{:?}", c.no_onset);
    let n = c.no_onset[0];
    assert!(!n.stable);
    // At the reported end the onset is at the lowest speed of the range, independently.
    let mut q = p.clone();
    q.cvs = n.from * (1.0 - 1e-3);
    let h = onset(&q, LOAD, DEFAULT_SCAN).unwrap().unwrap();
    assert!(
        h.speed < 2.0,
        "just below the end the onset is near 1 m/s: {}",
        h.speed
    );
    q.cvs = n.from * (1.0 + 1e-3);
    assert!(onset(&q, LOAD, DEFAULT_SCAN).unwrap().is_none());
}
