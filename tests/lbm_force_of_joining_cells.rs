//! Between control updates the force field is held (32 steps by default); a
//! gas cell that joins the surface in that time takes the mean force of its
//! liquid neighbours (as the paper authors' solver did, reference §1), not
//! whatever its slot held. Checked on a dam break with a periodic face: the
//! force field holds a smooth pattern in the liquid and a marker value in
//! the gas, and after every step's surface passes each joined cell must
//! hold the mean of its neighbours that were liquid before the step (read
//! through the periodic image across the face), to f32 rounding (1e-6
//! relative), and no cell that stayed put may have changed. Without a force
//! field the same scene runs as before (`tests/lbm_free_surface*.rs`).

use detailflow::lbm::lattice::{cell, Lattice};
use detailflow::lbm::{Collision, Face, FreeSurfaceConfig, LbmConfig, LbmSolver, Phase};
use detailflow::par::Par;

const MARK: f32 = 7.0;

/// The pattern a liquid cell holds at the start.
fn pattern(x: usize, y: usize, z: usize) -> [f32; 3] {
    [1e-5 * x as f32, -2e-4 + 1e-6 * y as f32, 3e-6 * (z as f32 - 3.5)]
}

/// Interior cells as (index, x, y, z).
fn interior(lat: &Lattice) -> Vec<(usize, usize, usize, usize)> {
    let d = lat.dims;
    let mut v = Vec::new();
    for z in 0..d.nz {
        for y in 0..d.ny {
            for x in 0..d.nx {
                v.push((d.interior(x, y, z), x, y, z));
            }
        }
    }
    v
}

/// The neighbour `i` of `idx`, read through its periodic image.
fn neighbour(lat: &Lattice, idx: usize, i: usize) -> usize {
    let n = lat.neighbour(idx, i);
    if lat.kind(n) == cell::GHOST {
        lat.dims.periodic_image(lat.dims.coords(n))
    } else {
        n
    }
}

#[test]
fn a_cell_joining_the_surface_takes_its_liquid_neighbours_mean_force() {
    let mut s = LbmSolver::new(LbmConfig {
        size: [40, 24, 8],
        faces: [[Face::Wall; 2], [Face::Wall; 2], [Face::Periodic; 2]],
        collision: Collision::bgk(0.5001),
        body_force: [0.0; 3],
        force_field: true,
    })
    .unwrap();
    s.enable_free_surface(FreeSurfaceConfig::default(), |x, y, _| {
        if x < 10 && y < 18 {
            Phase::Liquid
        } else {
            Phase::Gas
        }
    });
    let cells = interior(s.lattice());
    let liquid: Vec<bool> = cells
        .iter()
        .map(|&(i, ..)| cell::is_liquid(s.lattice().kind(i)))
        .collect();
    {
        let f = s.force_field_mut().unwrap();
        for (&(i, x, y, z), &wet) in cells.iter().zip(&liquid) {
            let v = if wet { pattern(x, y, z) } else { [MARK; 3] };
            for a in 0..3 {
                f[a][i] = v[a];
            }
        }
    }
    let par = Par::threads(2).unwrap();
    let (mut joined, mut checked_neighbours) = (0usize, 0usize);
    for step in 0..600 {
        let before_kind: Vec<u8> = cells.iter().map(|&(i, ..)| s.lattice().kind(i)).collect();
        let before: Vec<[f32; 3]> = {
            let f = s.force_field_mut().unwrap();
            cells.iter().map(|&(i, ..)| [f[0][i], f[1][i], f[2][i]]).collect()
        };
        let kind_of: std::collections::HashMap<usize, usize> =
            cells.iter().enumerate().map(|(k, &(i, ..))| (i, k)).collect();
        s.move_surface(&par);
        let lat_kinds: Vec<u8> = cells.iter().map(|&(i, ..)| s.lattice().kind(i)).collect();
        let expect: Vec<Option<[f32; 3]>> = cells
            .iter()
            .enumerate()
            .map(|(k, &(i, ..))| {
                if !(before_kind[k] == cell::GAS && lat_kinds[k] == cell::INTERFACE) {
                    return None;
                }
                let (mut sum, mut n) = ([0.0f64; 3], 0usize);
                for q in 1..19 {
                    let m = neighbour(s.lattice(), i, q);
                    if let Some(&km) = kind_of.get(&m) {
                        if cell::is_liquid(before_kind[km]) {
                            for a in 0..3 {
                                sum[a] += before[km][a] as f64;
                            }
                            n += 1;
                        }
                    }
                }
                assert!(n > 0, "step {step}: a joined cell without liquid neighbours");
                checked_neighbours += n;
                Some(sum.map(|v| (v / n as f64) as f32))
            })
            .collect();
        let f = s.force_field_mut().unwrap();
        for (k, &(i, x, y, z)) in cells.iter().enumerate() {
            let now = [f[0][i], f[1][i], f[2][i]];
            match expect[k] {
                Some(e) => {
                    joined += 1;
                    for a in 0..3 {
                        assert!(
                            (now[a] - e[a]).abs() <= 1e-6 * e[a].abs().max(1e-4),
                            "step {step}: joined cell ({x}, {y}, {z}) holds {now:?}, its liquid neighbours' mean is {e:?}"
                        );
                        assert!(now[a] != MARK);
                    }
                }
                None => assert_eq!(
                    now, before[k],
                    "step {step}: cell ({x}, {y}, {z}) did not join but changed"
                ),
            }
        }
        s.stream_collide(&par);
        s.complete_boundaries(&par);
    }
    assert!(joined > 1000, "too few cells joined the surface: {joined}");
    assert!(checked_neighbours > 3 * joined);
    assert!(s.first_non_finite().is_none());
}
