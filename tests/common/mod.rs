//! Helpers the lattice control tests share: a deterministic generator, the
//! force planes in the layout of `LbmControl::reference_forces`, a smooth
//! start, and the error of one force field against another as shares of the
//! largest control force.
#![allow(dead_code)] // each test crate uses its own part

use detailflow::lbm::LbmSolver;

/// The body force of the test lattices (gravity, lattice units).
pub const G: [f32; 3] = [0.0, -1e-5, 0.0];

/// A 64-bit LCG; the top 24 bits give a float in [0, 1).
pub struct Rng(pub u64);
impl Rng {
    /// The next value in [0, 1).
    pub fn f(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

/// The force planes over the interior, x fastest (the layout of `reference_forces`).
pub fn field(lbm: &mut LbmSolver) -> [Vec<f32>; 3] {
    let d = lbm.dims();
    let [nx, ny, nz] = d.size();
    let planes = lbm.force_field_mut().unwrap();
    let mut out = [0; 3].map(|_| vec![0.0; nx * ny * nz]);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                for a in 0..3 {
                    out[a][x + nx * (y + ny * z)] = planes[a][d.interior(x, y, z)];
                }
            }
        }
    }
    out
}

/// A smooth, non-uniform start (density and velocity varying over a few cells).
pub fn wavy(x: usize, y: usize, z: usize) -> (f32, [f32; 3]) {
    let (x, y, z) = (x as f32, y as f32, z as f32);
    (
        1.0 + 0.01 * (0.3 * x).sin(),
        [0.03 * (0.4 * y).sin(), 0.02 * (0.5 * z + x).cos(), 0.01],
    )
}

/// Force error against a reference, over the cells either field controls
/// (the reference off gravity, or the two fields apart).
pub struct Error {
    /// The largest control force `|f_ref − G|`.
    pub scale: f32,
    pub rms: f32,
    pub worst: f32,
    /// Share of those cells off by more than 5 % of `scale`.
    pub off: f32,
}

impl Error {
    /// Print the error as shares of the largest control force.
    pub fn print(&self, what: &str) {
        println!(
            "{what}: rms {:.2e} worst {:.2e} off {:.3} % of {:.2e}",
            self.rms / self.scale,
            self.worst / self.scale,
            100.0 * self.off,
            self.scale
        );
    }

    /// [`Error::print`], and hold the error to `rms` and to a share `off` of
    /// the cells off by more than 5 %.
    pub fn check(&self, what: &str, rms: f32, off: f32) {
        self.print(what);
        assert!(self.scale > 1e-5, "{what}: real forces ({:e})", self.scale);
        assert!(
            self.rms <= rms * self.scale,
            "{what}: rms {:e} of {:e}",
            self.rms,
            self.scale
        );
        assert!(self.off <= off, "{what}: {} off", self.off);
    }
}

pub fn compare(got: &[Vec<f32>; 3], reference: &[Vec<f32>; 3], select: impl Fn(usize) -> bool) -> Error {
    let (mut scale, mut worst, mut sq, mut n) = (0.0f32, 0.0f32, 0.0f64, 0usize);
    let mut diffs = Vec::new();
    for i in (0..got[0].len()).filter(|&i| select(i)) {
        let c = (0..3).map(|a| (reference[a][i] - G[a]).powi(2)).sum::<f32>().sqrt();
        let d = (0..3)
            .map(|a| (got[a][i] - reference[a][i]).powi(2))
            .sum::<f32>()
            .sqrt();
        if c > 0.0 || d > 0.0 {
            scale = scale.max(c);
            worst = worst.max(d);
            diffs.push(d);
            sq += (d as f64).powi(2);
            n += 1;
        }
    }
    let rms = (sq / n.max(1) as f64).sqrt() as f32;
    let off = diffs.iter().filter(|&&d| d > 0.05 * scale).count() as f32 / n.max(1) as f32;
    Error { scale, rms, worst, off }
}
