//! The vendored rapier factors its multibody's mass matrices with `DenseLu`
//! (`vendor/rapier3d-f64/SAFFRON.md`): nalgebra's LU with partial pivoting, computed the same
//! way on contiguous columns in reused buffers. Its factors and solutions must be nalgebra's,
//! bit for bit — the simulator's trajectories then are too.

use nalgebra::{DMatrix, DVector, LU};
use rapier3d_f64::dynamics::DenseLu;

/// A matrix whose partial pivoting swaps rows, with one column zero below its diagonal.
fn sample(n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| {
        let base = ((i * 7 + j * 13) % 11) as f64 / 5.0 - 1.0;
        if i == j {
            base + 0.1 * (i as f64).sin()
        } else if j == 2 && i > 2 {
            0.0
        } else {
            base * (1.0 + 1e-3 * (i * j) as f64)
        }
    })
}

fn bits(v: &DVector<f64>) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn factors_and_solves_as_nalgebra_bit_for_bit() {
    let mut lu = DenseLu::default();
    for n in [1, 2, 3, 5, 8, 31, 49, 70] {
        // The leading n × n block of a larger matrix, as the multibody factors it.
        let m = sample(n + 2);
        let reference = LU::new(m.view((0, 0), (n, n)).into_owned());
        lu.factor(&m, n);
        let factors_bits = |f: &DMatrix<f64>| f.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            factors_bits(lu.factors()),
            factors_bits(reference.lu_internal()),
            "factors, n = {n}"
        );
        let rhs = DVector::from_fn(n, |i, _| (i as f64 * 0.7).cos());
        let (mut x, mut x_ref) = (rhs.clone(), rhs.clone());
        assert_eq!(lu.solve_mut(&mut x), reference.solve_mut(&mut x_ref));
        assert_eq!(bits(&x), bits(&x_ref), "solution, n = {n}");
        // Several right-hand sides at once, in a view with a row stride.
        let mut wide = DMatrix::from_fn(2 * n, 3, |i, j| ((i * 3 + j) as f64 * 0.3).sin());
        let mut wide_ref = wide.clone();
        let mut every_other = wide.rows_with_step_mut(0, n, 1);
        assert!(lu.solve_mut(&mut every_other));
        assert!(reference.solve_mut(&mut wide_ref.rows_with_step_mut(0, n, 1)));
        let all_bits = |m: &DMatrix<f64>| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(
            all_bits(&wide),
            all_bits(&wide_ref),
            "three columns, n = {n}"
        );
        assert!(
            (lu.matrix() - m.view((0, 0), (n, n))).amax() < 1e-12,
            "n = {n}"
        );
    }
}

#[test]
fn a_zero_pivot_is_reported_as_nalgebra_reports_it() {
    let mut m = sample(4);
    m.column_mut(1).fill(0.0);
    let reference = LU::new(m.clone());
    let mut lu = DenseLu::default();
    lu.factor(&m, 4);
    assert_eq!(lu.factors(), reference.lu_internal());
    let (mut x, mut x_ref) = (DVector::from_element(4, 1.0), DVector::from_element(4, 1.0));
    assert!(!lu.solve_mut(&mut x));
    assert!(!reference.solve_mut(&mut x_ref));
    assert_eq!(bits(&x), bits(&x_ref));
}
