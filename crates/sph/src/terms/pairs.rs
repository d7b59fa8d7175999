//! The pairs of one particle inside the kernel support, with their geometry, for the pair
//! loops to sum over.
//!
//! Written by hand for speed, in three loops instead of one: gathering the neighbours'
//! offsets (and dropping the Verlet skin's misses without a branch), then the kernel factor
//! for all of them at once (square root and division in a branch-free loop the compiler
//! vectorises), then the sums in the pass itself. In one loop the unpredictable branches
//! on the skin and the kernel's shells and the latency of √ and ÷ dominated the step. The
//! arithmetic is the same operations in the same order as the scalar kernel, so the result
//! is bit-identical to evaluating each pair on its own.

use nalgebra::Vector3;

use crate::kernel::{KernelScale, SmoothingKernel};

/// Scratch buffers, reused from particle to particle by one thread.
#[derive(Default)]
pub struct SupportPairs {
    /// Neighbour index, x_i − x_j, r² and r, and (dW/dr)/r of each pair inside the support.
    pub j: Vec<u32>,
    dx: Vec<f64>,
    dy: Vec<f64>,
    dz: Vec<f64>,
    pub r2: Vec<f64>,
    pub r: Vec<f64>,
    pub f: Vec<f64>,
    len: usize,
}

impl SupportPairs {
    /// Fill with the neighbours in `list` (sorted, without i) that lie inside the support
    /// (0 < r² < support²), in list order.
    #[inline]
    pub fn gather<K: SmoothingKernel>(
        &mut self,
        kernel: &K,
        scale: &KernelScale,
        support2: f64,
        xi: &Vector3<f64>,
        position: &[Vector3<f64>],
        list: &[u32],
    ) {
        // The buffers only grow (a resize down and up again would refill them for every
        // particle); `len` says how much of them is this particle's.
        let n = list.len();
        if self.j.len() < n {
            for buffer in [&mut self.dx, &mut self.dy, &mut self.dz, &mut self.r2, &mut self.r, &mut self.f] {
                buffer.resize(n, 0.0);
            }
            self.j.resize(n, 0);
        }
        // Every entry is written at slot m; only those inside the support advance m.
        let mut m = 0;
        for &j in list {
            let x_ij = xi - position[j as usize];
            let r2 = x_ij.norm_squared();
            self.j[m] = j;
            self.dx[m] = x_ij.x;
            self.dy[m] = x_ij.y;
            self.dz[m] = x_ij.z;
            self.r2[m] = r2;
            m += usize::from(r2 < support2 && r2 != 0.0);
        }
        self.len = m;
        kernel.derivative_over_r_batch(&self.r2[..m], &mut self.r[..m], &mut self.f[..m], scale);
    }

    #[allow(clippy::len_without_is_empty)] // scratch, never asked whether empty
    pub fn len(&self) -> usize {
        self.len
    }

    /// x_i − x_j of pair k.
    #[inline]
    pub fn offset(&self, k: usize) -> Vector3<f64> {
        Vector3::new(self.dx[k], self.dy[k], self.dz[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::CubicSpline;

    /// The gathered pairs are exactly those the scalar test keeps, with bit-identical r and
    /// kernel factors (the passes rely on this to give the same results as before).
    #[test]
    fn matches_the_scalar_pair_test() {
        let h = 0.1;
        let kernel = CubicSpline;
        let scale = kernel.scale(h);
        let support2 = (2.0 * h) * (2.0 * h);
        let mut s = 7u64;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut position: Vec<Vector3<f64>> = (0..400).map(|_| Vector3::new(rnd(), rnd(), rnd()) * 0.5).collect();
        position.push(position[0]); // a coincident particle: r = 0 is not a pair
        position.push(position[0] + Vector3::new(2.0 * h, 0.0, 0.0)); // exactly on the support
        let xi = position[0];
        let list: Vec<u32> = (1..position.len() as u32).collect();
        let mut pairs = SupportPairs::default();
        pairs.gather(&kernel, &scale, support2, &xi, &position, &list);
        let expected: Vec<(u32, f64)> = list
            .iter()
            .filter_map(|&j| {
                let r2 = (xi - position[j as usize]).norm_squared();
                (r2 < support2 && r2 != 0.0).then(|| (j, kernel.derivative_over_r(r2.sqrt(), &scale)))
            })
            .collect();
        assert!(expected.len() > 20 && expected.len() < list.len() - 2);
        assert_eq!(pairs.len(), expected.len());
        for (k, (j, f)) in expected.iter().enumerate() {
            assert_eq!(pairs.j[k], *j);
            assert_eq!(pairs.f[k].to_bits(), f.to_bits(), "pair {k}");
            assert_eq!(pairs.r[k].to_bits(), pairs.r2[k].sqrt().to_bits());
        }
    }
}
