use detailflow::lbm::lattice::cell;
use detailflow::par::Par;
use detailflow::scene::builtin::Prepared;
fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let p = Prepared::from_file(std::path::Path::new(&a[0]), None).unwrap();
    let (from, to): (u64, u64) = (a[1].parse().unwrap(), a[2].parse().unwrap());
    let par = Par::threads(2).unwrap();
    let mut s = p.solver(&par).unwrap();
    let [nx, ny, nz] = s.dims().size();
    for k in 1..=to {
        s.step(&par);
        if a.len() > 3 && k >= from {
            let c: Vec<usize> = a[3].split(',').map(|v| v.parse().unwrap()).collect();
            let lat = s.lattice();
            let idx = lat.dims.interior(c[0], c[1], c[2]);
            let fs = s.free_surface().unwrap();
            let mut kinds = String::new();
            for i in 1..19 {
                let kd = lat.kind(lat.neighbour(idx, i));
                kinds.push(match kd {
                    cell::FLUID => 'F',
                    cell::INTERFACE => 'I',
                    cell::GAS => '.',
                    cell::SOLID => '#',
                    _ => '?',
                });
            }
            let m = s.moments(c[0], c[1], c[2]);
            println!(
                "step {k}: kind {} flag {:#x} mass {:.4} rho {:.4} |u| {:.4} nbs {kinds}",
                lat.kind(idx),
                lat.flags[idx],
                fs.mass(idx),
                m.rho,
                (m.u[0] * m.u[0] + m.u[1] * m.u[1] + m.u[2] * m.u[2]).sqrt()
            );
            continue;
        }
        if k >= from && k % 20 == 0 {
            let (mut best, mut at) = (0.0f32, [0usize; 3]);
            for z in 0..nz {
                for y in 0..ny {
                    for x in 0..nx {
                        if s.is_fluid(x, y, z) {
                            let m = s.moments(x, y, z);
                            let v = (m.u[0] * m.u[0] + m.u[1] * m.u[1] + m.u[2] * m.u[2]).sqrt();
                            if v > best || !v.is_finite() {
                                best = v;
                                at = [x, y, z];
                            }
                        }
                    }
                }
            }
            let [x, y, z] = at;
            let m = s.moments(x, y, z);
            let lat = s.lattice();
            let idx = lat.dims.interior(x, y, z);
            let mut kinds = String::new();
            for i in 1..19 {
                let kd = lat.kind(lat.neighbour(idx, i));
                kinds.push(match kd {
                    cell::FLUID => 'F',
                    cell::INTERFACE => 'I',
                    cell::GAS => '.',
                    cell::SOLID => '#',
                    _ => '?',
                });
            }
            println!(
                "step {k}: |u| {best:.4} at {at:?} kind {} rho {:.3} u [{:.3},{:.3},{:.3}] fill {:.3} nbs {kinds}",
                lat.kind(idx),
                m.rho,
                m.u[0],
                m.u[1],
                m.u[2],
                s.fill(x, y, z)
            );
            if !best.is_finite() {
                return;
            }
        }
    }
}
