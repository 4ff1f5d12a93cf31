//! The regression check's tests against scipy 1.17 (`ks_2samp(method="exact")`,
//! `fisher_exact`, Holm by hand, `beta.ppf` for Clopper–Pearson), computed once by
//! tests/fixtures/stats/make_shift_fixtures.py. Python is not needed to run these tests.

use std::path::Path;

use reachgrasp::analysis::shift::{clopper_pearson, fisher_exact, holm, ks_two_sample};
use serde_json::Value;

fn fixtures() -> Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/stats/shift.json");
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[track_caller]
fn close(what: &str, got: f64, want: f64) {
    // Relative 1e-9, or 1e-14 absolute for p-values near zero.
    assert!((got - want).abs() <= 1e-9 * want.abs() + 1e-14, "{what}: got {got:.15e}, scipy {want:.15e}");
}

#[test]
fn ks_two_sample_matches_scipy_exact() {
    let f = fixtures();
    let cases = f["ks_2samp"].as_array().unwrap();
    assert_eq!(cases.len(), 8);
    for c in cases {
        let name = c["name"].as_str().unwrap();
        let t = ks_two_sample(&nums(&c["a"]), &nums(&c["b"])).unwrap();
        close(&format!("{name} D"), t.d, c["d"].as_f64().unwrap());
        close(&format!("{name} p"), t.p_value, c["p_value"].as_f64().unwrap());
    }
}

#[test]
fn fisher_exact_matches_scipy() {
    for c in fixtures()["fisher_exact"].as_array().unwrap() {
        let t: Vec<u64> = c["table"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
        close(&format!("fisher {t:?}"), fisher_exact(t[0], t[1], t[2], t[3]), c["p_value"].as_f64().unwrap());
    }
}

#[test]
fn holm_and_clopper_pearson_match_scipy() {
    let f = fixtures();
    let adj = holm(&nums(&f["holm"]["p"]));
    for (i, (g, w)) in adj.iter().zip(nums(&f["holm"]["adjusted"])).enumerate() {
        close(&format!("holm[{i}]"), *g, w);
    }
    for c in f["clopper_pearson"].as_array().unwrap() {
        let (k, n) = (c["k"].as_u64().unwrap(), c["n"].as_u64().unwrap());
        let (lo, hi) = clopper_pearson(k, n, c["level"].as_f64().unwrap());
        close(&format!("cp {k}/{n} low"), lo, c["low"].as_f64().unwrap());
        close(&format!("cp {k}/{n} high"), hi, c["high"].as_f64().unwrap());
    }
}
