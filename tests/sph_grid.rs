//! Neighbour search (cell-linked lists) equals brute force: random,
//! clustered and lattice sets with particles exactly on cell faces, at 1 and
//! 2 threads, for the fluid lists, the boundary lists and radius queries.
//! Tolerance: none — the same f32 predicate `|x_j − x_i|² < r²` must give
//! exactly the same sets.

use detailflow::par::Par;
use detailflow::sph::{Grid, NeighbourLists};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

fn brute(pos: [&[f32]; 3], p: [f32; 3], r: f32, skip: Option<usize>) -> Vec<u32> {
    let r2 = r * r;
    let mut v: Vec<u32> = (0..pos[0].len())
        .filter(|&j| Some(j) != skip)
        .filter(|&j| {
            let dx = pos[0][j] - p[0];
            let dy = pos[1][j] - p[1];
            let dz = pos[2][j] - p[2];
            dx * dx + dy * dy + dz * dz < r2
        })
        .map(|j| j as u32)
        .collect();
    v.sort_unstable();
    v
}

fn check(
    xs: &[f32],
    ys: &[f32],
    zs: &[f32],
    lo: [f32; 3],
    hi: [f32; 3],
    r: f32,
    bnd: Option<(&[f32], &[f32], &[f32])>,
) {
    let pos = [xs, ys, zs];
    // the boundary grid on its own cells, then on cells aligned with the
    // fluid grid's over a box reaching past it (as the solver builds them)
    for (threads, aligned) in [(1, false), (2, false), (1, true), (2, true)] {
        let par = Par::threads(threads).unwrap();
        let reach = (lo.map(|v| v - r), hi.map(|v| v + r));
        let mut grid = Grid::spanning(lo, hi, r, reach);
        grid.build(pos, &par).unwrap();
        let mut bgrid = if aligned {
            let g = Grid::aligned(lo.map(|v| v - 0.37 * r), hi.map(|v| v + 0.21 * r), &grid);
            assert_eq!(g.cell_size(), grid.cell_size(), "the aligned grid shares the edge");
            g
        } else {
            Grid::new(lo, hi, r)
        };
        if let Some((bx, by, bz)) = bnd {
            bgrid.build([bx, by, bz], &par).unwrap();
        }
        let mut lists = NeighbourLists::default();
        let bview = bnd.map(|(bx, by, bz)| (&bgrid, [bx, by, bz]));
        lists.build(pos, &grid, r, bview, &par);
        let mut total = 0;
        for i in 0..xs.len() {
            let p = [xs[i], ys[i], zs[i]];
            let mut got = lists.of(i).to_vec();
            got.sort_unstable();
            let want = brute(pos, p, r, Some(i));
            assert_eq!(
                got, want,
                "particle {i} at {p:?}, {threads} thread(s), aligned {aligned}"
            );
            total += got.len();
            if let Some((bx, by, bz)) = bnd {
                let mut got = lists.boundary_of(i).to_vec();
                got.sort_unstable();
                assert_eq!(
                    got,
                    brute([bx, by, bz], p, r, None),
                    "boundary of particle {i}, aligned {aligned}"
                );
            }
        }
        assert_eq!(total, lists.fluid_pairs());
        // radius queries from arbitrary points, radii below, at and above the cell size
        let mut rng = Rng(99);
        for q in 0..200 {
            let p: [f32; 3] = std::array::from_fn(|a| lo[a] - 0.1 + (hi[a] - lo[a] + 0.2) * rng.next());
            let rq = r * [0.5, 1.0, 2.3][q % 3];
            let mut got = Vec::new();
            grid.for_each_within(p, rq, |j, _| got.push(j));
            got.sort_unstable();
            assert_eq!(got, brute(pos, p, rq, None), "query at {p:?} r {rq}");
        }
    }
}

#[test]
fn random_particles_match_brute_force() {
    let mut rng = Rng(1);
    let n = 3000;
    let (lo, hi) = ([-0.3, 0.0, 0.1], [0.7, 0.5, 0.6]);
    let gen = |rng: &mut Rng, a: usize| lo[a] + (hi[a] - lo[a]) * rng.next() * 0.9999;
    let xs: Vec<f32> = (0..n).map(|_| gen(&mut rng, 0)).collect();
    let ys: Vec<f32> = (0..n).map(|_| gen(&mut rng, 1)).collect();
    let zs: Vec<f32> = (0..n).map(|_| gen(&mut rng, 2)).collect();
    let bx: Vec<f32> = (0..500).map(|_| gen(&mut rng, 0)).collect();
    let by: Vec<f32> = (0..500).map(|_| gen(&mut rng, 1)).collect();
    let bz: Vec<f32> = (0..500).map(|_| gen(&mut rng, 2)).collect();
    check(&xs, &ys, &zs, lo, hi, 0.06, Some((&bx, &by, &bz)));
}

#[test]
fn clustered_particles_match_brute_force() {
    // Three tight clusters (hundreds of neighbours per particle) and a sparse background.
    let mut rng = Rng(7);
    let centres = [[0.2, 0.2, 0.2], [0.7, 0.3, 0.5], [0.5, 0.8, 0.8]];
    let (mut xs, mut ys, mut zs) = (Vec::new(), Vec::new(), Vec::new());
    for (c, &cen) in centres.iter().enumerate() {
        let spread = [0.01, 0.03, 0.08][c];
        for _ in 0..800 {
            xs.push(cen[0] + spread * (rng.next() - 0.5));
            ys.push(cen[1] + spread * (rng.next() - 0.5));
            zs.push(cen[2] + spread * (rng.next() - 0.5));
        }
    }
    for _ in 0..300 {
        xs.push(rng.next() * 0.999);
        ys.push(rng.next() * 0.999);
        zs.push(rng.next() * 0.999);
    }
    check(&xs, &ys, &zs, [0.0; 3], [1.0; 3], 0.05, None);
}

#[test]
fn particles_on_cell_faces_match_brute_force() {
    // A lattice whose nodes lie exactly on cell faces (spacing = half the cell
    // edge), plus copies nudged by one ulp either way, at distances equal to
    // the radius: the borderline cases of both the cell assignment and `<`.
    let lo = [0.0f32; 3];
    let r = 0.125f32; // exact in binary
    let g = Grid::new(lo, [1.0; 3], r);
    let c = g.cell_size();
    let (mut xs, mut ys, mut zs) = (Vec::new(), Vec::new(), Vec::new());
    let m = (0.99 / c * 2.0) as usize;
    for k in 0..m {
        for j in 0..m {
            for i in 0..m {
                let p = [i, j, k].map(|v| v as f32 * 0.5 * c);
                if (i + j + k) % 3 == 0 {
                    xs.push(p[0]);
                    ys.push(p[1]);
                    zs.push(p[2]);
                }
                if (i * 7 + j * 3 + k) % 11 == 0 {
                    xs.push(f32::from_bits(p[0].to_bits() + 1));
                    ys.push(p[1]);
                    zs.push(if p[2] > 0.0 {
                        f32::from_bits(p[2].to_bits() - 1)
                    } else {
                        p[2]
                    });
                }
                if (i + 2 * j + 5 * k) % 13 == 0 {
                    xs.push(p[0] * (r / (0.5 * c)));
                    ys.push(p[1] * (r / (0.5 * c)));
                    zs.push(p[2]);
                }
            }
        }
    }
    // keep inside the box
    let keep: Vec<usize> = (0..xs.len())
        .filter(|&i| xs[i] < 0.999 && ys[i] < 0.999 && zs[i] < 0.999)
        .collect();
    let pick = |v: &[f32]| keep.iter().map(|&i| v[i]).collect::<Vec<f32>>();
    let (xs, ys, zs) = (pick(&xs), pick(&ys), pick(&zs));
    assert!(xs.len() > 1000);
    check(&xs, &ys, &zs, lo, [1.0; 3], r, None);
}

#[test]
fn a_particle_outside_the_box_is_named() {
    let mut g = Grid::new([0.0; 3], [1.0; 3], 0.1);
    let xs = [0.5, 0.5, f32::NAN, 2.0];
    let ys = [0.5; 4];
    let zs = [0.5; 4];
    let e = g.build([&xs, &ys, &zs], &Par::Seq).unwrap_err();
    assert_eq!(e.particle, 2);
    assert!(e.to_string().contains("particle 2"), "{e}");
}
