//! The Pareto front of (cost, error) points: the points no other point beats in both.

/// `true` for every point not dominated by another: no other point has cost ≤ and error ≤ with at least one of
/// them strictly smaller. Equal points do not dominate each other (both stay on the front). Points with a
/// non-finite coordinate are never on the front and dominate nothing.
///
/// ```
/// use detailflow::report::pareto::front;
/// // (seconds, error)
/// let on = front(&[(1.0, 0.1), (2.0, 0.01), (3.0, 0.05), (0.5, 0.2)]);
/// assert_eq!(on, [true, true, false, true]);
/// ```
pub fn front(points: &[(f64, f64)]) -> Vec<bool> {
    let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    // Sort by cost, then error; sweep keeping the best error seen among strictly cheaper points.
    let mut order: Vec<usize> = (0..points.len()).filter(|&i| ok(&points[i])).collect();
    order.sort_by(|&a, &b| {
        let (pa, pb) = (points[a], points[b]);
        pa.0.total_cmp(&pb.0).then(pa.1.total_cmp(&pb.1))
    });
    let mut on = vec![false; points.len()];
    let mut best = f64::INFINITY; // lowest error among points of lower cost, or of equal cost and lower error
    let mut k = 0;
    while k < order.len() {
        // points of equal cost form a group: within it only the lowest error can survive
        let cost = points[order[k]].0;
        let mut end = k;
        while end < order.len() && points[order[end]].0 == cost {
            end += 1;
        }
        let group_min = order[k..end].iter().map(|&i| points[i].1).fold(f64::INFINITY, f64::min);
        for &i in &order[k..end] {
            let e = points[i].1;
            on[i] = e == group_min && e < best;
        }
        best = best.min(group_min);
        k = end;
    }
    on
}

/// Brute-force twin of [`front`] (quadratic; for tests).
pub fn front_brute_force(points: &[(f64, f64)]) -> Vec<bool> {
    let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    points
        .iter()
        .map(|p| {
            ok(p)
                && !points
                    .iter()
                    .any(|q| ok(q) && q.0 <= p.0 && q.1 <= p.1 && (q.0 < p.0 || q.1 < p.1))
        })
        .collect()
}
