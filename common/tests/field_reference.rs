//! The field model against independent IGRF-14 values from ppigrf 2.1.0 (geodetic), generated
//! once by `tools/make_igrf_vectors.py` into `tests/data/igrf14_reference.csv`: points inside
//! the map, at its corners, in the Atlantic study region, around the globe, at other dates
//! (2020-2029) and altitudes (1-100 km). Tolerances from the issue: 10 nT and 0.05 degrees.

use geonav_common::field::{FieldModel, ModelKind, parse_date};

#[test]
fn igrf14_matches_the_committed_reference_vectors() {
    let text = include_str!("data/igrf14_reference.csv");
    let mut rows = 0;
    let (mut worst_nt, mut worst_deg) = (0.0f64, 0.0f64);
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |k: usize| f[k].parse::<f64>().unwrap();
        let (lon, lat, alt) = (num(0), num(1), num(2));
        let model = FieldModel::new(ModelKind::Igrf14, parse_date(f[3]).unwrap(), alt).unwrap();
        let v = model.at(lon, lat).unwrap();
        for (name, got, want) in
            [("X", v.x_nt, num(4)), ("Y", v.y_nt, num(5)), ("Z", v.z_nt, num(6)), ("H", v.h_nt, num(7)), ("F", v.f_nt, num(8))]
        {
            let err = (got - want).abs();
            worst_nt = worst_nt.max(err);
            assert!(err <= 10.0, "{name} at {line}: got {got:.2}, reference {want:.2}");
        }
        for (name, got, want) in [("D", v.d_deg, num(9)), ("I", v.i_deg, num(10))] {
            let err = (got - want).abs();
            worst_deg = worst_deg.max(err);
            assert!(err <= 0.05, "{name} at {line}: got {got:.4}, reference {want:.4}");
        }
        rows += 1;
    }
    assert!(rows >= 50, "only {rows} reference rows");
    eprintln!("{rows} points: worst component error {worst_nt:.3} nT, worst angle error {worst_deg:.5} deg");
}
