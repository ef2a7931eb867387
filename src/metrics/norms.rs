//! Error norms against a reference.

/// Relative L2 error `‖a − b‖₂ / ‖b‖₂`.
pub fn l2_relative(a: &[f64], reference: &[f64]) -> f64 {
    assert_eq!(a.len(), reference.len(), "norm of arrays of different length");
    let num: f64 = a.iter().zip(reference).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = reference.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

/// Largest absolute difference.
pub fn linf(a: &[f64], reference: &[f64]) -> f64 {
    assert_eq!(a.len(), reference.len(), "norm of arrays of different length");
    a.iter().zip(reference).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    #[test]
    fn norms() {
        assert!((super::l2_relative(&[1.0, 2.0], &[1.0, 1.0]) - (0.5f64).sqrt()).abs() < 1e-12);
        assert_eq!(super::linf(&[1.0, -2.0], &[0.0, 0.0]), 2.0);
    }
}
