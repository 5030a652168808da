//! von Schlippe's root count from the crossing frequencies of its one delayed channel
//! (`crates/core/src/switches.rs`) against the argument principle along the imaginary
//! axis, which it replaced in the onset scan; and the onsets the scan finds with each,
//! over a dense grid of parameters in both sign conventions, including gears whose
//! stability is lost, regained and lost again, and gears where a second pair of roots
//! crosses while the first is still unstable.

use shimmy_core::hopf::{self, Linear, StabilityCount, System};
use shimmy_core::onset::{Gear, HopfPoint, DEFAULT_SCAN};
use shimmy_core::params::{Parameters, TyreKind};
use shimmy_core::tyre::LawScalar;

const LOAD: f64 = 9000.0;

/// The gear with every root count taken by the argument principle: the onset scan as it
/// was before the crossing frequencies.
struct ByArgument<'a>(Gear<'a>);

impl System for ByArgument<'_> {
    fn dimension(&self) -> usize {
        self.0.dimension()
    }
    fn rhs<S: LawScalar>(&self, speed: f64, x: &[S], delayed: &[S], dx: &mut [S]) {
        self.0.rhs(speed, x, delayed, dx)
    }
    fn delay(&self, speed: f64) -> f64 {
        self.0.delay(speed)
    }
    fn equilibrium(&self, speed: f64) -> Result<Vec<f64>, hopf::OnsetError> {
        self.0.equilibrium(speed)
    }
    fn jacobians(&self, speed: f64, x: &[f64]) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
        self.0.jacobians(speed, x)
    }
    fn unstable_count_at(&self, speed: f64) -> Result<usize, hopf::OnsetError> {
        Ok(self.stability_at(speed)?.unstable)
    }
    fn stability_at(&self, speed: f64) -> Result<StabilityCount, hopf::OnsetError> {
        Ok(hopf::count_unstable(&hopf::linearise(&self.0, speed)?))
    }
}

/// Kinematics × caster × relaxation length × string stiffness × structural damping.
fn grid() -> Vec<Parameters> {
    let mut out = Vec::new();
    for kinematics in [1.0, 2.0] {
        for e in [0.05, 0.1, 0.2, 0.3] {
            for sigma in [0.2, 0.3, 0.45] {
                for cvs in [0.6e6, 1.2411e6, 2.4e6] {
                    for c in [2.0, 10.0, 40.0] {
                        let mut p = Parameters {
                            tyre: TyreKind::VON_SCHLIPPE,
                            ..Parameters::default()
                        };
                        for (name, value) in [
                            ("vonSchlippeKinematics", kinematics),
                            ("e", e),
                            ("sigma", sigma),
                            ("cvs", cvs),
                            ("c", c),
                        ] {
                            p.set(name, value).unwrap();
                        }
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

fn describe(p: &Parameters) -> String {
    format!(
        "kinematics {:?}, e {}, sigma {}, cvs {}, c {}",
        p.kinematics, p.e, p.sigma, p.cvs, p.c
    )
}

#[test]
fn the_crossing_frequency_count_is_the_argument_principle_count() {
    let speeds: Vec<f64> = (0..40).map(|i| 150f64.powf(i as f64 / 39.0)).collect();
    let (mut compared, mut most) = (0, 0);
    for p in grid() {
        let gear = Gear::new(&p, LOAD).unwrap();
        for &v in &speeds {
            let lin: Linear = hopf::linearise(&gear, v).unwrap();
            let by_argument = hopf::count_unstable(&lin).unstable;
            let by_switches = hopf::count_by_switches(&lin)
                .unwrap_or_else(|| panic!("undecided at V = {v}: {}", describe(&p)));
            assert_eq!(
                by_switches.unstable,
                by_argument,
                "V = {v}: {}",
                describe(&p)
            );
            // The gear's own fast path (arrays on the stack) counts the same.
            assert_eq!(gear.unstable_count_at(v).unwrap(), by_argument);
            compared += 1;
            most = most.max(by_argument);
        }
    }
    println!("{compared} counts compared, up to {most} roots in the right half-plane");
    assert!(most >= 4, "the grid has gears with a second unstable pair");
}

fn agree(new: &[HopfPoint], old: &[hopf::Crossing], what: &str) -> f64 {
    assert_eq!(new.len(), old.len(), "{what}: {new:?} against {old:?}");
    let mut largest: f64 = 0.0;
    for (a, b) in new.iter().zip(old) {
        let dv = (a.speed - b.speed).abs();
        assert!(dv <= 1e-9, "{what}: onset {} against {}", a.speed, b.speed);
        assert!((a.omega - b.omega).abs() <= 1e-9 * b.omega, "{what}: omega");
        assert_eq!(
            (a.unstable_below, a.unstable_above),
            (b.unstable_below, b.unstable_above),
            "{what}"
        );
        assert_eq!(a.criticality, b.criticality, "{what}");
        largest = largest.max(dv);
    }
    largest
}

#[test]
fn every_crossing_is_where_the_argument_principle_scan_finds_it() {
    let (mut largest, mut crossings, mut several, mut second_pair) = (0.0_f64, 0, 0, 0);
    for p in grid().into_iter().filter(|p| p.c == 10.0) {
        let new = shimmy_core::onset::hopf_points(&p, LOAD, DEFAULT_SCAN).unwrap();
        let old =
            hopf::hopf_points(&ByArgument(Gear::new(&p, LOAD).unwrap()), DEFAULT_SCAN).unwrap();
        largest = largest.max(agree(&new, &old, &describe(&p)));
        crossings += new.len();
        several += usize::from(new.len() > 1);
        second_pair += usize::from(new.iter().any(|h| h.unstable_above >= 4));
    }
    println!(
        "{crossings} crossings, {several} gears with more than one, {second_pair} with a second \
         unstable pair; largest onset difference {largest:e} m/s"
    );
    assert!(several > 0 && second_pair > 0);
}
