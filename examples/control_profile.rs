//! The control update of the paper's T-junction (Fig. 5) on the cell raster
//! and on nodes, alternated in one process from the same state: the best of
//! `rounds` rounds of `reps` updates per spacing, by phase. The updates
//! sample the populations (`LbmControl::update`); runs sample the sweep's
//! moments instead (`update_swept`, see `bench --case control_lbm`).
//!
//! `cargo run --release --example control_profile -- THREADS REPS ROUNDS`
//! (e.g. `-- 1 20 8`).

use detailflow::par::Par;
use detailflow::scene::TJunction;
use detailflow::world::World;
fn main() {
    let args: Vec<usize> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let (threads, reps, rounds) = (args[0], args[1], args[2]);
    let scene = TJunction::default();
    let units = scene.units().unwrap();
    let par = Par::threads(threads).unwrap();
    let lbm = scene.solver().unwrap();
    let control = scene.control(&lbm).unwrap().unwrap();
    let mut world = World::new(lbm, par.clone()).with_control(control);
    let warm = (2.0 * 0.45 * 120.0 / units.gravity[1].abs()).sqrt() as u64;
    par.install(|| {
        for _ in 0..warm {
            world.step().unwrap();
        }
        let mut ctls: Vec<_> = [1usize, 2]
            .iter()
            .map(|&s| {
                TJunction {
                    node_spacing: s,
                    ..scene
                }
                .control(&world.lbm)
                .unwrap()
                .unwrap()
            })
            .collect();
        let mut best = vec![[f64::MAX; 5]; 2];
        for _ in 0..rounds {
            for (k, c) in ctls
                .iter_mut()
                .enumerate()
                .filter(|(k, _)| std::env::var("ONLY").map_or(true, |o| o == k.to_string()))
            {
                c.stats.phase_seconds = [0.0; 4];
                let t0 = std::time::Instant::now();
                for _ in 0..reps {
                    c.update(&mut world.lbm, &par);
                }
                let tot = 1e3 * t0.elapsed().as_secs_f64() / reps as f64;
                let p = c.stats.phase_seconds.map(|s| 1e3 * s / reps as f64);
                let row = [tot, p[0], p[1], p[2], p[3]];
                for i in 0..5 {
                    best[k][i] = best[k][i].min(row[i]);
                }
            }
        }
        for (k, s) in [1, 2].iter().enumerate() {
            eprintln!(
                "spacing {s}: best ms per update {:.3} (bin {:.3} sample {:.3} gather {:.3} scatter {:.3})",
                best[k][0], best[k][1], best[k][2], best[k][3], best[k][4]
            );
        }
    });
}
