//! wasm-bindgen-test suite of the WebAssembly API, run in Node by
//! `wasm-pack test --node -- --test web` (see scripts/test.sh). Native builds compile it empty.
#![cfg(target_arch = "wasm32")]

use cloe_drone::wasm::{
    Playground, default_scenario, normalize_scenario, preset, validate_scenario,
};
use cloe_drone::{Scenario, Simulation};
use wasm_bindgen::JsValue;
use wasm_bindgen_test::*;

fn js(json: &str) -> JsValue {
    js_sys::JSON::parse(json).unwrap()
}

fn get(v: &JsValue, key: &str) -> JsValue {
    js_sys::Reflect::get(v, &JsValue::from_str(key)).unwrap()
}

#[wasm_bindgen_test]
fn steps_advance_time_and_history() {
    let mut pg = Playground::new(js(r#"{"horizon": 1.0}"#)).unwrap();
    assert_eq!(pg.time(), 0.0);
    assert_eq!(pg.history_length(), 1);
    assert_eq!(pg.step(100), 100);
    assert!((pg.time() - 0.1).abs() < 1e-12);
    assert_eq!(pg.history_length(), 1 + 100 / 20);
    assert!(!pg.done());
    // Stepping past the horizon stops at it.
    assert_eq!(pg.step(10_000), 900);
    assert!(pg.done());
    assert_eq!(pg.step(10), 0);
    assert_eq!(pg.progress(), 1.0);
    assert_eq!(pg.t(0).length() as usize, pg.history_length());
    assert_eq!(pg.t(50).length(), 1);
    assert_eq!(pg.t(10_000).length(), 0);
    assert_eq!(pg.case_numbers(), vec![1, 2, 3]);
    pg.reset();
    assert_eq!(pg.time(), 0.0);
    assert_eq!(pg.history_length(), 1);
}

#[wasm_bindgen_test]
fn series_and_report_equal_the_native_core() {
    let json = r#"{"horizon": 0.5, "seed": 11, "record_every": 5}"#;
    let mut pg = Playground::new(js(json)).unwrap();
    pg.run_to_end();
    let mut sim = Simulation::new(Scenario::from_json(json).unwrap()).unwrap();
    sim.run_to_end();
    let h = sim.history();
    assert_eq!(pg.t(0).to_vec(), h.t);
    for i in 0..6 {
        assert_eq!(pg.true_state(i, 0).unwrap().to_vec(), h.q[i]);
        assert_eq!(pg.measured(i, 0).unwrap().to_vec(), h.y[i]);
        for c in 0..3 {
            assert_eq!(pg.output(c, i, 0).unwrap().to_vec(), h.cases[c].w[i]);
        }
    }
    for k in 0..9 {
        assert_eq!(pg.theta_hat(2, k, 0).unwrap().to_vec(), h.cases[2].theta[k]);
    }
    let report = pg.report().unwrap();
    let cases = js_sys::Array::from(&get(&report, "cases"));
    assert_eq!(cases.length(), 3);
    let c0 = cases.get(0);
    let theta_hat: Vec<f64> = js_sys::Array::from(&get(&c0, "theta_hat"))
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(
        theta_hat,
        cloe_drone::Report::of(&sim).cases[0].theta_hat.to_vec()
    );
    assert_eq!(get(&c0, "diverged").as_bool(), Some(false));
    assert_eq!(pg.csv(), cloe_drone::output::history_csv(&sim));
}

#[wasm_bindgen_test]
fn the_true_theta_series_follows_the_schedule_and_is_empty_without_one() {
    let json = r#"{"horizon": 0.5, "record_every": 5, "plant": {"theta": [1.7857,0.1786,70.4225,70.4225,35.2113,-1,1,0,9.81], "events": [{"at": 0.2, "scale": {"mass": 0.8}}]}}"#;
    let mut pg = Playground::new(js(json)).unwrap();
    pg.run_to_end();
    let mut sim = Simulation::new(Scenario::from_json(json).unwrap()).unwrap();
    sim.run_to_end();
    for k in 0..9 {
        assert_eq!(
            pg.theta_true(k, 0).unwrap().to_vec(),
            sim.history().theta_true[k]
        );
    }
    let th1 = pg.theta_true(0, 0).unwrap().to_vec();
    assert_eq!(th1.len(), pg.history_length());
    assert_eq!(th1[0], 1.7857);
    assert_eq!(*th1.last().unwrap(), 1.7857 / 0.8);
    assert!(pg.theta_true(9, 0).is_err());
    let mut plain = Playground::new(js(r#"{"horizon": 0.1}"#)).unwrap();
    plain.run_to_end();
    assert!(plain.theta_true(0, 0).unwrap().to_vec().is_empty());
}

#[wasm_bindgen_test]
fn bad_input_throws_errors_naming_the_field() {
    for (json, field) in [
        (r#"{"dt": 0}"#, "`dt`"),
        (r#"{"bogus": true}"#, "`bogus`"),
        (
            r#"{"cases": {"nested": {"lambda": [5, 5, 5, 100, 100, -1]}}}"#,
            "cases.nested.lambda[5]",
        ),
        (r#"{"seed": 1.5}"#, "`seed`"),
        (r#"{"horizon": "long"}"#, "`horizon`"),
    ] {
        let msg = validate_scenario(js(json)).unwrap_or_else(|| panic!("{json} accepted"));
        assert!(msg.contains(field), "{json}: {msg}");
        let err = Playground::new(js(json)).err().expect("constructor throws");
        let text = js_sys::Error::from(err).message().as_string().unwrap();
        assert!(text.contains(field), "{text}");
    }
    // NaN is not a number a scenario may hold.
    let obj = js_sys::Object::new();
    js_sys::Reflect::set(&obj, &"dt".into(), &JsValue::from_f64(f64::NAN)).unwrap();
    assert!(validate_scenario(obj.into()).unwrap().contains("`dt`"));
    assert!(validate_scenario(js("[1, 2]")).is_some());
    assert!(validate_scenario(JsValue::from_str("x")).is_some());
    // undefined means the defaults.
    assert!(validate_scenario(JsValue::UNDEFINED).is_none());
    assert!(preset("nope").is_err());
    let pg = Playground::new(js("{}")).unwrap();
    assert!(pg.output(7, 0, 0).is_err());
    assert!(pg.true_state(6, 0).is_err());
    assert!(pg.theta_hat(0, 9, 0).is_err());
}

#[wasm_bindgen_test]
fn defaults_presets_and_normalization_round_trip() {
    let d = default_scenario().unwrap();
    let text = js_sys::JSON::stringify(&d).unwrap().as_string().unwrap();
    assert_eq!(Scenario::from_json(&text).unwrap(), Scenario::default());
    let p = preset("case2").unwrap();
    let text = js_sys::JSON::stringify(&p).unwrap().as_string().unwrap();
    assert_eq!(
        Scenario::from_json(&text).unwrap(),
        Scenario::preset("case2").unwrap()
    );
    let n = normalize_scenario(js(r#"{"seed": 5}"#)).unwrap();
    assert_eq!(get(&n, "seed").as_f64(), Some(5.0));
    assert_eq!(get(&n, "dt").as_f64(), Some(1e-3));
}

#[wasm_bindgen_test]
fn divergence_is_reported_not_nan() {
    let mut pg = Playground::new(js(
        r#"{"horizon": 2, "cases": {"physics": {"gamma": [1e7,1e7,1e7,1e7,1e7,1e7,1e7,1e7,1e7]}}}"#,
    ))
    .unwrap();
    pg.run_to_end();
    let report = pg.report().unwrap();
    let c0 = js_sys::Array::from(&get(&report, "cases")).get(0);
    assert_eq!(get(&c0, "diverged").as_bool(), Some(true));
    let d = get(&c0, "divergence");
    assert!(get(&d, "reason").as_string().unwrap().len() > 5);
    assert!(
        pg.output(0, 0, 0)
            .unwrap()
            .to_vec()
            .iter()
            .all(|v| v.is_finite())
    );
}

#[wasm_bindgen_test]
fn errors_carry_the_field_and_kind() {
    for (json, field, kind) in [
        (r#"{"dt": 0}"#, "dt", "out_of_range"),
        (r#"{"bogus": true}"#, "bogus", "unknown_field"),
        (
            r#"{"cases": {"admittance": {"lambda2": [20, 2, 2, 2, 2, 2]}}}"#,
            "cases.admittance.lambda2[0]",
            "relation",
        ),
        (r#"{"horizon": "long"}"#, "horizon", "wrong_type"),
    ] {
        for err in [
            Playground::new(js(json)).err().expect("constructor throws"),
            normalize_scenario(js(json)).expect_err("normalize throws"),
        ] {
            assert_eq!(
                get(&err, "field").as_string().as_deref(),
                Some(field),
                "{json}"
            );
            assert_eq!(
                get(&err, "kind").as_string().as_deref(),
                Some(kind),
                "{json}"
            );
            let text = js_sys::Error::from(err).message().as_string().unwrap();
            assert!(text.contains(field), "{text}");
        }
    }
}

#[wasm_bindgen_test]
fn case_info_lists_every_registered_case() {
    let info = js_sys::Array::from(&cloe_drone::wasm::case_info().unwrap());
    assert_eq!(info.length() as usize, cloe_drone::estimator::Cases::COUNT);
    for (i, c) in info.iter().enumerate() {
        assert_eq!(get(&c, "number").as_f64(), Some(i as f64 + 1.0));
        assert_eq!(
            get(&c, "key").as_string().unwrap(),
            cloe_drone::estimator::Cases::KEYS[i]
        );
        let theory = js_sys::Array::from(&get(&c, "theory"));
        assert_eq!(theory.get(0).as_string().as_deref(), Some("lyapunov"));
    }
}

#[wasm_bindgen_test]
fn update_reruns_one_case_with_the_bits_of_a_full_run() {
    let base = r#"{"horizon": 2, "seed": 4, "record_every": 5}"#;
    let changed = r#"{"horizon": 2, "seed": 4, "record_every": 5, "cases": {"admittance": {"gamma": [40,20,4000,4000,4000,20,20,20,2000]}}}"#;
    let mut pg = Playground::new(js(base)).unwrap();
    pg.run_to_end();
    let rerun = pg.update(js(changed)).unwrap();
    assert_eq!(get(&rerun, "drone").as_bool(), Some(false));
    let cases: Vec<f64> = js_sys::Array::from(&get(&rerun, "cases"))
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(cases, vec![2.0]);
    let mut fresh = Playground::new(js(changed)).unwrap();
    fresh.run_to_end();
    assert_eq!(pg.csv(), fresh.csv());
    let text = |v: JsValue| js_sys::JSON::stringify(&v).unwrap().as_string().unwrap();
    assert_eq!(text(pg.report().unwrap()), text(fresh.report().unwrap()));
    // A change of the drone re-runs everything from t = 0.
    let rerun = pg.update(js(r#"{"horizon": 2, "seed": 5}"#)).unwrap();
    assert_eq!(get(&rerun, "drone").as_bool(), Some(true));
    assert_eq!(pg.time(), 0.0);
}

#[wasm_bindgen_test]
fn report_with_bound_matches_the_native_bound() {
    let json = r#"{"horizon": 3, "seed": 2}"#;
    let mut pg = Playground::new(js(json)).unwrap();
    pg.run_to_end();
    let r = pg.report_with_bound().unwrap();
    let mut sim = Simulation::new(Scenario::from_json(json).unwrap()).unwrap();
    sim.run_to_end();
    let mut native = cloe_drone::Report::of(&sim);
    native.add_crlb(&cloe_drone::analysis::crlb::CramerRaoBound::of(sim.scenario()).unwrap());
    let text = |v: JsValue| js_sys::JSON::stringify(&v).unwrap().as_string().unwrap();
    let expect = serde_json::to_string(&native).unwrap();
    let got: serde_json::Value = serde_json::from_str(&text(r)).unwrap();
    let expect: serde_json::Value = serde_json::from_str(&expect).unwrap();
    // Compare the bound's fields (JSON numbers: JS writes -1 where serde writes -1.0).
    for c in 0..3 {
        for key in ["crlb_pct", "efficiency"] {
            let num = |v: &serde_json::Value| -> Vec<Option<f64>> {
                v.as_array().unwrap().iter().map(|x| x.as_f64()).collect()
            };
            assert_eq!(
                num(&got["cases"][c][key]),
                num(&expect["cases"][c][key]),
                "{key}"
            );
        }
    }
    let c0 = &got["cases"][0];
    assert!(c0["crlb_pct"][0].as_f64().unwrap() > 0.0 && c0["crlb_pct"][4].is_null());
}

#[wasm_bindgen_test]
fn cramer_rao_columns_equal_report_with_bound_and_cover_a_seed_change() {
    let json = r#"{"horizon": 3, "seed": 2}"#;
    let mut pg = Playground::new(js(json)).unwrap();
    pg.run_to_end();
    let text = |v: &JsValue| js_sys::JSON::stringify(v).unwrap().as_string().unwrap();
    let with = pg.report_with_bound().unwrap();
    let mut cr = cloe_drone::wasm::CramerRao::new(js(json)).unwrap();
    assert!(!cr.done());
    assert!(
        cr.columns(pg.report().unwrap()).is_err(),
        "no columns before the bound"
    );
    // In uneven chunks: the same bits as reportWithBound's one-go bound.
    let mut chunks = 0;
    while !cr.step(777).unwrap() {
        chunks += 1;
        assert!(cr.progress() > 0.0 && cr.progress() < 1.0);
    }
    assert!(chunks == 3 && cr.done() && cr.progress() == 1.0, "{chunks}");
    assert_eq!(cr.samples(), 3001.0);
    let cols = js_sys::Array::from(&cr.columns(pg.report().unwrap()).unwrap());
    let cases = js_sys::Array::from(&get(&with, "cases"));
    assert_eq!(cols.length(), 3);
    for c in 0..3 {
        let (col, case) = (cols.get(c), cases.get(c));
        assert_eq!(get(&col, "case").as_f64(), get(&case, "case").as_f64());
        assert_eq!(text(&get(&col, "crlb_pct")), text(&get(&case, "crlb_pct")));
        assert_eq!(
            text(&get(&col, "efficiency")),
            text(&get(&case, "efficiency"))
        );
    }
    assert_eq!(get(&cols.get(0), "measures_velocity").as_bool(), Some(true));
    // The seed and the cases' settings do not change the bound; the drone does.
    assert!(cr.covers(js(r#"{"horizon": 3, "seed": 9}"#)).unwrap());
    assert!(
        cr.covers(js(
            r#"{"horizon": 3, "seed": 2, "cases": {"physics": {"enabled": false}}}"#
        ))
        .unwrap()
    );
    assert!(!cr.covers(js(r#"{"horizon": 4, "seed": 2}"#)).unwrap());
    let err = cloe_drone::wasm::CramerRao::new(js(r#"{"dt": 0}"#))
        .err()
        .expect("throws");
    assert_eq!(get(&err, "field").as_string().as_deref(), Some("dt"));
}

#[wasm_bindgen_test]
fn family_runner_equals_the_core_family_run() {
    use cloe_drone::wasm::FamilyRunner;
    let json = r#"{"horizon": 4, "seed": 3}"#;
    let mut fr = FamilyRunner::new(
        js(json),
        2.0,
        7.0,
        2.0,
        JsValue::UNDEFINED,
        JsValue::UNDEFINED,
    )
    .unwrap();
    assert_eq!(fr.total(), 4);
    assert_eq!(fr.seeds(), vec![3.0, 4.0]);
    let mut order = Vec::new();
    while let Some(done) = Some(fr.run_next().unwrap()).filter(|v| !v.is_null()) {
        order.push((
            get(&done, "member").as_f64().unwrap(),
            get(&done, "seed").as_f64().unwrap(),
        ));
    }
    assert_eq!(order, vec![(0.0, 3.0), (0.0, 4.0), (1.0, 3.0), (1.0, 4.0)]);
    assert_eq!(fr.runs_done(), 4);
    let base = Scenario::from_json(json).unwrap();
    let members = cloe_drone::analysis::family::draw(2, 7);
    let native =
        cloe_drone::analysis::family::run(&base, &members, &[3, 4], 1, false, &|_, _| {}).unwrap();
    assert_same_json(&fr.stats().unwrap(), &native);
}

/// `got` (a JS value) and `expect` (a core value) as the same JSON, numbers compared as f64
/// (JS writes 3 where serde writes 3.0).
fn assert_same_json(got: &JsValue, expect: &impl serde::Serialize) {
    let got: serde_json::Value =
        serde_json::from_str(&js_sys::JSON::stringify(got).unwrap().as_string().unwrap()).unwrap();
    let expect: serde_json::Value =
        serde_json::from_str(&serde_json::to_string(expect).unwrap()).unwrap();
    fn same(a: &serde_json::Value, b: &serde_json::Value) -> bool {
        use serde_json::Value::*;
        match (a, b) {
            (Number(x), Number(y)) => x.as_f64() == y.as_f64(),
            (Array(x), Array(y)) => x.len() == y.len() && x.iter().zip(y).all(|(p, q)| same(p, q)),
            (Object(x), Object(y)) => {
                x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| same(v, w)))
            }
            _ => a == b,
        }
    }
    assert!(same(&got, &expect), "{got}\n{expect}");
}

#[wasm_bindgen_test]
fn family_runner_with_the_bound_in_chunks_equals_the_core_family_run() {
    use cloe_drone::wasm::FamilyRunner;
    let json = r#"{"horizon": 3, "seed": 5}"#;
    let mut fr =
        FamilyRunner::new(js(json), 2.0, 4.0, 1.0, JsValue::TRUE, JsValue::UNDEFINED).unwrap();
    assert!(fr.with_bound());
    assert_eq!(fr.bounds_total(), 2);
    let mut kinds = String::new();
    let mut last = -1.0;
    loop {
        let w = fr.step(997.0).unwrap();
        if w.is_null() {
            break;
        }
        let kind = get(&w, "kind").as_string().unwrap();
        kinds.push(if kind == "bound" { 'b' } else { 'r' });
        // Progress counts the bounds' work, monotonically.
        let done = fr.bounds_done() + fr.runs_done() as f64;
        assert!(done >= last, "{done} < {last}");
        last = done;
    }
    // Per drone: its bound (a creation step, then chunks of 997 samples), then its run.
    let groups: Vec<&str> = kinds.split_terminator('r').collect();
    assert_eq!(groups.len(), 2, "{kinds}");
    assert!(
        groups
            .iter()
            .all(|g| g.len() >= 2 && g.chars().all(|c| c == 'b')),
        "{kinds}"
    );
    assert_eq!(fr.bounds_done(), 2.0);
    let base = Scenario::from_json(json).unwrap();
    let members = cloe_drone::analysis::family::draw(2, 4);
    let native =
        cloe_drone::analysis::family::run(&base, &members, &[5], 1, true, &|_, _| {}).unwrap();
    assert!(native.cases[0].crlb_pct.is_some());
    assert_same_json(&fr.stats().unwrap(), &native);
    // Bad arguments name their field.
    let err = fr.step(0.0).expect_err("throws");
    assert_eq!(get(&err, "field").as_string().as_deref(), Some("n"));
    let err = FamilyRunner::new(
        js(json),
        2.0,
        4.0,
        1.0,
        JsValue::from_f64(1.0),
        JsValue::UNDEFINED,
    )
    .err()
    .expect("throws");
    assert_eq!(get(&err, "field").as_string().as_deref(), Some("crlb"));
    let text = js_sys::Error::from(err).message().as_string().unwrap();
    assert!(text.contains("crlb must be true or false"), "{text}");
}

#[wasm_bindgen_test]
fn family_runner_errors_carry_the_field() {
    use cloe_drone::wasm::FamilyRunner;
    for (json, drones, seed, seeds, field) in [
        ("{}", 0.0, 1.0, 1.0, "drones"),
        ("{}", 2.5, 1.0, 1.0, "drones"),
        ("{}", 51.0, 1.0, 1.0, "drones"),
        ("{}", 2.0, -1.0, 1.0, "family_seed"),
        ("{}", 2.0, 1.0, 11.0, "seeds"),
        ("{}", 2.0, 1.0, f64::NAN, "seeds"),
        (r#"{"dt": 0}"#, 2.0, 1.0, 1.0, "dt"),
    ] {
        let err = FamilyRunner::new(
            js(json),
            drones,
            seed,
            seeds,
            JsValue::UNDEFINED,
            JsValue::UNDEFINED,
        )
        .err()
        .expect("throws");
        assert_eq!(
            get(&err, "field").as_string().as_deref(),
            Some(field),
            "{json} {drones} {seed} {seeds}"
        );
        let text = js_sys::Error::from(err).message().as_string().unwrap();
        assert!(text.contains(field), "{text}");
    }
}

/// The page's refine (`Refiner`, a case at a time) gives the bits of `cloe run --refine` (the
/// core's `Report::add_refined`) for the same scenario and estimates; Cases 2 and 3 share
/// their fit; a report without a Gauss–Newton case has nothing to refine; bad input throws.
#[wasm_bindgen_test]
fn refiner_equals_the_native_refine() {
    use cloe_drone::analysis::refine::{Measurements, RefineSettings};
    use cloe_drone::wasm::Refiner;
    let mut s = Scenario::robust();
    s.horizon = 4.0;
    let json = serde_json::to_string(&s).unwrap();
    let mut pg = Playground::new(js(&json)).unwrap();
    pg.run_to_end();
    let report = pg.report().unwrap();
    let mut rf = Refiner::new(js(&json), report).unwrap();
    assert_eq!(rf.case_numbers(), vec![1, 2, 3]);
    assert_eq!(rf.progress(), 0.0);
    assert!(!rf.step());
    assert!((rf.progress() - 1.0 / 3.0).abs() < 1e-12);
    // Case 2's step also refines Case 3 (the same batch problem).
    assert!(rf.step());
    assert!(rf.done());
    let mut sim = Simulation::new(s.clone()).unwrap();
    sim.run_to_end();
    let mut native = cloe_drone::Report::of(&sim);
    native.add_refined(
        &Measurements::fly(&s).unwrap(),
        None,
        &RefineSettings::default(),
    );
    let expect: Vec<serde_json::Value> = native
        .cases
        .iter()
        .map(|c| serde_json::json!({ "case": c.case, "refined": c.refined }))
        .collect();
    assert_same_json(&rf.results().unwrap(), &expect);
    // The paper's laws: nothing to refine.
    let mut pg = Playground::new(JsValue::UNDEFINED).unwrap();
    pg.step(10);
    let paper = Refiner::new(JsValue::UNDEFINED, pg.report().unwrap()).unwrap();
    assert!(paper.done() && paper.case_numbers().is_empty() && paper.progress() == 1.0);
    let err = Refiner::new(
        js(&json),
        js(r#"{"cases": [{"case": 9, "theta_hat": [1,1,1,1,1,1,1,1,1]}]}"#),
    )
    .err()
    .unwrap();
    assert_eq!(get(&err, "field").as_string().unwrap(), "report");
}
