//! The surge front of a liquid spreading along +x, measured the way the
//! lattice solver's dam break measures it ([`crate::metrics::column_front`]:
//! where the liquid's thickness along the floor, linear between column
//! centres, falls to half a resolution length).
//!
//! Columns are `width` wide along x, counted from `x0`, and span the whole
//! height and the slab's `depth` (z). A column's liquid thickness is the
//! volume of the particles in it, `n V`, over its floor area `width · depth`.
//! With `width` the particle spacing this is the lattice criterion (a column
//! one cell wide holding half a cell of liquid) with the spacing for the
//! cell: a lone particle ahead of the front (`V / (width · depth)` thick)
//! does not count, a film half a spacing thick does.

/// Surge front (m) of the particles at x positions `xs`, each of volume
/// `volume`; `bins` is scratch space, reused between calls (no allocation
/// once it has grown). Returns `x0` when no column qualifies.
pub fn surge_front(xs: &[f32], volume: f32, x0: f32, width: f32, depth: f32, bins: &mut Vec<u32>) -> f32 {
    assert!(width > 0.0 && depth > 0.0, "column width and depth must be positive");
    let far = xs.iter().fold(x0, |m, &x| m.max(x));
    let n = ((far - x0) / width).floor() as usize + 1;
    bins.clear();
    bins.resize(n, 0);
    for &x in xs {
        let k = ((x - x0) / width).floor();
        if k >= 0.0 {
            bins[(k as usize).min(n - 1)] += 1;
        }
    }
    // thickness n V / (width · depth), against width / 2
    let per = (volume / (width * depth)) as f64;
    let f = crate::metrics::column_front(n, x0 as f64, width as f64, 0.5 * width as f64, |k| bins[k] as f64 * per);
    f as f32
}

#[cfg(test)]
mod tests {
    use super::surge_front;

    #[test]
    fn a_film_half_a_spacing_thick_is_the_front_a_lone_particle_is_not() {
        let d = 0.01f32;
        let v = d * d * d;
        let depth = 4.0 * d;
        let mut xs = Vec::new();
        // a block 10 columns long, 2 layers high, 4 deep: thickness 2d
        for i in 0..10 {
            for _ in 0..8 {
                xs.push((i as f32 + 0.5) * d);
            }
        }
        // a film one layer high over columns 10..13 (thickness d ≥ d/2)
        for i in 10..13 {
            for _ in 0..4 {
                xs.push((i as f32 + 0.5) * d);
            }
        }
        // column 13: one particle (d/4 thick), column 20: a lone spray particle
        xs.push(13.5 * d);
        xs.push(20.5 * d);
        let mut bins = Vec::new();
        let f = surge_front(&xs, v, 0.0, d, depth, &mut bins);
        // column 12 is d thick, column 13 d/4: d/2 is crossed two thirds of the way from centre 12 to 13
        assert!((f - (12.5 + 2.0 / 3.0) * d).abs() < 1e-6, "front {f}");
        // two particles in column 13 make it half a spacing thick, column 14 holds none: the front is at its centre
        xs.push(13.2 * d);
        let f = surge_front(&xs, v, 0.0, d, depth, &mut bins);
        assert!((f - 13.5 * d).abs() < 1e-6, "front {f}");
        assert_eq!(surge_front(&[], v, 0.0, d, depth, &mut bins), 0.0);
    }
}
