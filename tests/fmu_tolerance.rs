//! The importer's tolerance (fmi2SetupExperiment) is the integrator's, unless the
//! parameter `tolerance` was set explicitly, before or after it; the log says which is in
//! force. A tolerance outside the parameter's range is brought to its nearest bound with
//! fmi2Warning; one that is not a positive number is refused.

mod common;
use common::*;
use nose_gear_shimmy::fmi::api::*;
use nose_gear_shimmy::fmi::types::*;

const DEFAULT_TOLERANCE: f64 = 3e-9;

struct Run {
    fmu: Fmu,
}

impl Run {
    fn new() -> Run {
        let fmu = Fmu::instantiate("tolerance");
        unsafe { assert_eq!(fmi2SetDebugLogging(fmu.c, 1, 0, std::ptr::null()), fmi2OK) };
        fmu.log.take();
        Run { fmu }
    }
    fn set_tolerance(&self, tol: f64) {
        assert_eq!(
            unsafe { fmi2SetReal(self.fmu.c, &vr_of("tolerance"), 1, &tol) },
            fmi2OK
        );
    }
    fn setup(&self, tol: Option<f64>) -> fmi2Status {
        unsafe {
            fmi2SetupExperiment(
                self.fmu.c,
                tol.is_some() as fmi2Boolean,
                tol.unwrap_or(0.0),
                0.0,
                0,
                0.0,
            )
        }
    }
    fn initialise(&self) {
        unsafe {
            assert_eq!(fmi2EnterInitializationMode(self.fmu.c), fmi2OK);
            let speed = 30.0;
            assert_eq!(fmi2SetReal(self.fmu.c, &vr_of("V"), 1, &speed), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(self.fmu.c), fmi2OK);
        }
    }
    fn tolerance(&self) -> f64 {
        self.fmu.real(vr_of("tolerance"))
    }
    /// ψ after 1 s in 50 ms steps, as bits (long enough for the step sizes, and so the
    /// result, to depend on the tolerance).
    fn psi(&self) -> u64 {
        let mut t = 0.0;
        self.fmu.run(&mut t, 0.05, 20);
        self.fmu.real(vr_of("psi")).to_bits()
    }
    fn messages(&self) -> String {
        self.fmu
            .log
            .take()
            .into_iter()
            .map(|m| m.3)
            .collect::<Vec<_>>()
            .join("\n")
    }
}

fn psi_with(setup: Option<f64>, parameter: Option<f64>) -> u64 {
    let r = Run::new();
    if let Some(p) = parameter {
        r.set_tolerance(p);
    }
    assert_eq!(r.setup(setup), fmi2OK);
    r.initialise();
    r.psi()
}

#[test]
fn the_importers_tolerance_is_used_and_the_log_says_so() {
    let r = Run::new();
    assert_eq!(r.setup(Some(1e-6)), fmi2OK);
    let log = r.messages();
    assert!(
        log.contains("relative tolerance is the importer's, 0.000001"),
        "{log}"
    );
    r.initialise();
    assert_eq!(r.tolerance(), 1e-6);
    let importer = r.psi();
    // The same as setting the parameter to that value, and not the default's result.
    assert_eq!(importer, psi_with(None, Some(1e-6)));
    assert_ne!(importer, psi_with(None, None));
    // Without a tolerance from the importer the parameter's default is used.
    assert_eq!(
        psi_with(None, None),
        psi_with(Some(DEFAULT_TOLERANCE), None)
    );
}

#[test]
fn an_explicit_parameter_wins_whichever_comes_first() {
    let explicit = psi_with(None, Some(1e-10));
    // Set before fmi2SetupExperiment.
    let r = Run::new();
    r.set_tolerance(1e-10);
    assert_eq!(r.setup(Some(1e-6)), fmi2OK);
    let log = r.messages();
    assert!(log.contains("tolerance 0.000001 not used"), "{log}");
    r.initialise();
    assert_eq!(r.tolerance(), 1e-10);
    assert_eq!(r.psi(), explicit);
    // Set after it, in initialization mode.
    let r = Run::new();
    assert_eq!(r.setup(Some(1e-6)), fmi2OK);
    unsafe { assert_eq!(fmi2EnterInitializationMode(r.fmu.c), fmi2OK) };
    r.set_tolerance(1e-10);
    let speed = 30.0;
    unsafe {
        assert_eq!(fmi2SetReal(r.fmu.c, &vr_of("V"), 1, &speed), fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(r.fmu.c), fmi2OK);
    }
    assert_eq!(r.tolerance(), 1e-10);
    assert_eq!(r.psi(), explicit);
}

#[test]
fn a_tolerance_outside_the_range_is_brought_into_it_with_a_warning() {
    for (given, used) in [(0.5, 1e-2), (1e-20, 1e-14)] {
        let r = Run::new();
        assert_eq!(r.setup(Some(given)), fmi2Warning);
        let log = r.fmu.log.take();
        assert!(
            log.iter()
                .any(|m| m.1 == fmi2Warning && m.3.contains("outside")),
            "{log:?}"
        );
        r.initialise();
        assert_eq!(r.tolerance(), used);
    }
}

#[test]
fn a_tolerance_that_is_not_a_positive_number_is_refused_and_changes_nothing() {
    for bad in [0.0, -1e-6, f64::NAN, f64::INFINITY] {
        let r = Run::new();
        assert_eq!(r.setup(Some(bad)), fmi2Error, "{bad}");
        let log = r.messages();
        assert!(log.contains("must be a finite number > 0"), "{log}");
        // Still in the instantiated state, the tolerance untouched: a correct call works.
        assert_eq!(r.setup(None), fmi2OK);
        unsafe { assert_eq!(fmi2EnterInitializationMode(r.fmu.c), fmi2OK) };
        assert_eq!(r.tolerance(), DEFAULT_TOLERANCE);
    }
}

#[test]
fn the_explicit_flag_travels_with_the_fmu_state() {
    let r = Run::new();
    r.set_tolerance(1e-10);
    let c = r.fmu.c;
    unsafe {
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), fmi2OK);
        let mut size = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), fmi2OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(
            fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size),
            fmi2OK
        );
        assert_eq!(fmi2Reset(c), fmi2OK);
        let mut restored: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const fmi2Byte, size, &mut restored),
            fmi2OK
        );
        assert_eq!(fmi2SetFMUstate(c, restored), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut state), fmi2OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut restored), fmi2OK);
    }
    assert_eq!(r.setup(Some(1e-6)), fmi2OK);
    r.initialise();
    assert_eq!(
        r.tolerance(),
        1e-10,
        "the restored state remembers the explicit set"
    );
}
