//! The disturbed world's models against the packages that publish them, at points and times of
//! our own (`tools/make_world_vectors.py`, run once; the outputs are in `tests/data/`):
//! - the crust, degrees 16-133 of WMMHR-2025, against `wmmhr` 1.2.4 (within 0.5 nT per component);
//! - the daily variation against DIFI-8 in `pyDIFI` 8.1.5 (within 0.1 nT per component);
//! - the data files compiled in against the checksums in `common/data/README.md`.

use geonav_common::disturbance::lithosphere::InternalCoefficients;
use geonav_common::disturbance::sq::SqModel;
use sha2::{Digest, Sha256};

fn rows(text: &str) -> impl Iterator<Item = Vec<f64>> + '_ {
    text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse::<f64>().expect("a number")).collect())
}

#[test]
fn the_crust_matches_the_wmmhr_package() {
    let crust = InternalCoefficients::wmmhr_band(16, 133);
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for r in rows(include_str!("data/wmmhr_crust_reference.csv")) {
        let got = crust.at(r[0], r[1], r[2]);
        for k in 0..3 {
            let err = (got[k] - r[3 + k]).abs();
            worst = worst.max(err);
            assert!(err <= 0.5, "component {k} at {r:?}: got {:.3} nT", got[k]);
        }
        n += 1;
    }
    assert!(n >= 24, "only {n} points");
    eprintln!("{n} points: worst crust error {worst:.2e} nT");
}

#[test]
fn the_daily_variation_matches_pydifi() {
    let model = SqModel::difi8();
    let epoch = chrono::NaiveDate::from_ymd_opt(2000, 1, 1).unwrap().and_hms_opt(0, 0, 0).unwrap();
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for r in rows(include_str!("data/difi8_sq_reference.csv")) {
        let t = chrono::NaiveDate::from_ymd_opt(r[2] as i32, r[3] as u32, r[4] as u32)
            .unwrap()
            .and_hms_opt(r[5] as u32, r[6] as u32, 0)
            .unwrap();
        let mjd2000 = (t - epoch).num_seconds() as f64 / 86_400.0;
        let got = model.field(r[0], r[1], 0.0, mjd2000, r[7]);
        for k in 0..3 {
            let err = (got[k] - r[8 + k]).abs();
            worst = worst.max(err);
            assert!(err <= 0.1, "component {k} at {r:?}: got {:.3} nT", got[k]);
        }
        n += 1;
    }
    assert!(n >= 24, "only {n} points");
    eprintln!("{n} points: worst Sq error {worst:.2e} nT");
}

#[test]
fn the_compiled_data_files_are_the_published_ones() {
    for (name, bytes, sha) in [
        ("WMMHR.COF", &include_bytes!("../data/WMMHR.COF")[..], "8851d40e57a1d948cb56d49b837612844890a941f93a73846a122b6c1182d504"),
        ("DIFI8.DBL", &include_bytes!("../data/DIFI8.DBL")[..], "69ac93ed533e6654af7582942cab90c8e200c93fc442ae80300f7c246e7e34bf"),
    ] {
        let got: String = Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(got, sha, "{name} differs from the copy common/data/README.md describes");
    }
}
