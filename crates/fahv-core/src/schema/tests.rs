use super::*;

fn parker() -> Vehicle {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../python/fahv/vehicles/parker2007.toml"))
            .expect("parker2007.toml");
    Vehicle::from_toml_str(&text, "parker2007.toml").expect("vehicle")
}

fn field_of(r: Result<impl std::fmt::Debug>) -> String {
    r.expect_err("should fail").field().unwrap_or("<none>").to_string()
}

#[test]
fn the_default_spec_resolves_to_case_1_of_from_trim() {
    let v = parker();
    let sc = ScenarioSpec::default().resolve(&v, None).unwrap();
    let want = Scenario::from_trim(v, 7710.0, 85000.0, 100.0, 2000.0).unwrap();
    assert_eq!(sc, want);
}

#[test]
fn bad_values_name_their_field() {
    let v = parker();
    let with = |f: &dyn Fn(&mut ScenarioSpec)| {
        let mut s = ScenarioSpec::default();
        f(&mut s);
        s.resolve(&v, None)
    };
    assert_eq!(field_of(with(&|s| s.dt = -1.0)), "dt");
    assert_eq!(field_of(with(&|s| s.dt = 0.5)), "dt");
    assert_eq!(field_of(with(&|s| s.record_every = 0)), "record_every");
    assert_eq!(field_of(with(&|s| s.controller = "pid".into())), "controller");
    assert_eq!(field_of(with(&|s| s.controller_options.gains_h[2] = f64::NAN)), "controller_options.gains_h");
    assert_eq!(field_of(with(&|s| s.controller_options.smc_k[1] = 0.0)), "controller_options.smc_k");
    assert_eq!(field_of(with(&|s| s.uncertainty.C_M = 0.0)), "uncertainty.C_M");
    assert_eq!(field_of(with(&|s| s.prefilter.order = 3)), "prefilter.order");
    assert_eq!(field_of(with(&|s| s.dispersions.mass = 1.0)), "dispersions.mass");
    assert_eq!(field_of(with(&|s| s.v0 = -5.0)), "V0");
    assert_eq!(field_of(with(&|s| s.final_window = -1.0)), "final_window");
    let lim = Some(Limits { phi_c: [0.1, 0.1], delta_e: [-0.3, 0.3] });
    assert_eq!(field_of(with(&|s| s.controller_options.limits = lim)), "controller_options.limits.phi_c");
}

#[test]
fn mass_and_inertia_factors_scale_the_truth_only() {
    let v = parker();
    let spec = ScenarioSpec { mass_scale: 1.1, inertia_scale: 0.8, ..ScenarioSpec::default() };
    let sc = spec.resolve(&v, None).unwrap();
    assert_eq!((sc.truth.m, sc.truth.iyy), (v.m * 1.1, v.iyy * 0.8));
    assert_eq!((sc.design.m, sc.design.iyy), (v.m, v.iyy));
}

#[test]
fn files_map_key_by_key_and_errors_carry_line_column_and_path() {
    let text = "name = \"x\"\ndt = 0.002\n[controller_options]\ngains_h = [0.2, 0.3, 0.5, 7.0]\n[metrics]\ntracking_from = 40.0\n[montecarlo]\nruns = 3\n";
    let doc = ScenarioDocument::from_toml_str(text, "x.toml").unwrap();
    assert_eq!((doc.scenario.dt, doc.scenario.tracking_from, doc.montecarlo.runs), (0.002, 40.0, Some(3)));
    let bad = "dt = 0.001\n[controller_options]\ngains_h = [0.2, \"a\", 0.5, 7.0]\n";
    let Err(Error::Parse { at, field, .. }) = ScenarioDocument::from_toml_str(bad, "b.toml") else { panic!() };
    assert_eq!((at.line, field.as_deref()), (Some(3), Some("controller_options.gains_h")));
    let unknown = "dt = 0.001\n\n[prefilter]\nomega = 0.06\nomgea = 1.0\n";
    let Err(Error::Parse { at, field, message }) = ScenarioDocument::from_toml_str(unknown, "u.toml") else { panic!() };
    assert_eq!((at.line, at.column), (Some(5), Some(1)), "{message}");
    assert_eq!(field.as_deref(), Some("prefilter.omgea"), "{message}");
    let Err(e) = ScenarioDocument::from_toml_str("[montecarlo]\nruns = 0\n", "m.toml") else { panic!() };
    assert!(matches!(&e, Error::Invalid { at: Some(at), .. } if at.line == Some(2)), "{e:?}");
    let loc = file::locate_field("dt = 1\n[metrics]\nsettle_eps = 0\n", "f", "settle_eps").unwrap();
    assert_eq!(loc.line, Some(3));
}
