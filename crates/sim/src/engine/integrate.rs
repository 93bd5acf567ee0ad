//! Integration: the leapfrog kick and drift of every particle, and the streaming loops they run.

use super::grains::PerGrain;
use super::state::Particles;
use super::PARALLEL_PARTICLES;
use crate::Vec3;

/// f64 values per parallel work item of the streaming passes.
const PARTICLE_CHUNK: usize = 3 * 8192;

// Vec3 is nalgebra's #[repr(C)] [f64; 3]: a slice of them is a slice of 3n f64.
const _: () = assert!(std::mem::size_of::<Vec3>() == 3 * std::mem::size_of::<f64>());

fn flat(v: &[Vec3]) -> &[f64] {
    // SAFETY: Vec3 is a repr(C) array of three f64 with no padding (asserted above).
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const f64, 3 * v.len()) }
}

fn flat_mut(v: &mut [Vec3]) -> &mut [f64] {
    // SAFETY: as in `flat`; the borrow is exclusive.
    unsafe { std::slice::from_raw_parts_mut(v.as_mut_ptr() as *mut f64, 3 * v.len()) }
}

/// Whether the streaming passes go to the thread pool: for large scenes, and only when it has a
/// second thread (element by element, they give the same bits either way; a pool of one only
/// adds a hand-off per pass).
fn chunked(n: usize) -> bool {
    n >= PARALLEL_PARTICLES && rayon::current_num_threads() > 1
}

/// The range of each velocity component over the particles: a box every velocity lies in, so
/// that how far any particle can move, on its own or against the container, is bounded without
/// a pass over them (`Lists::update`). Empty (lo above hi) where there is no velocity; a NaN
/// never widens it (the health check names such a grain).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct VelocityRange {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
}

impl VelocityRange {
    pub const EMPTY: VelocityRange = VelocityRange {
        lo: [f64::INFINITY; 3],
        hi: [f64::NEG_INFINITY; 3],
    };
    pub const UNKNOWN: VelocityRange = VelocityRange {
        lo: [f64::NEG_INFINITY; 3],
        hi: [f64::INFINITY; 3],
    };

    #[inline]
    pub fn include(&mut self, v: &Vec3) {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(v[k]);
            self.hi[k] = self.hi[k].max(v[k]);
        }
    }

    pub fn union(mut self, other: VelocityRange) -> VelocityRange {
        for k in 0..3 {
            self.lo[k] = self.lo[k].min(other.lo[k]);
            self.hi[k] = self.hi[k].max(other.hi[k]);
        }
        self
    }

    /// The largest |v dt - d| of a velocity v in the range: how far a particle can move over a
    /// step dt against a frame that moved by d (d = 0: on its own).
    pub fn farthest(&self, dt: f64, d: &Vec3) -> f64 {
        let mut sum = 0.0;
        for k in 0..3 {
            if self.lo[k] <= self.hi[k] {
                let far = (self.hi[k] * dt - d[k]).max(d[k] - self.lo[k] * dt);
                sum += far * far;
            }
        }
        sum.sqrt()
    }
}

/// Kicks every particle by the whole step (two half kicks fused) and drifts it, and readies the
/// accumulators of the coming evaluation; `p.velocity_range` then bounds the velocities.
pub(crate) fn kick_drift(p: &mut Particles, dt: f64, rotation: bool) {
    if let Some(g) = p.grains.take() {
        grains_kick_drift(p, &g, dt, rotation);
        p.grains = Some(g);
        return;
    }
    let (kick, spin) = (dt / p.mass, dt / p.inertia);
    if p.sparse() {
        sparse_kick_drift(p, kick, spin, dt, rotation)
    } else {
        dense_kick_drift(p, kick, spin, dt, rotation)
    }
}

/// Without gravity only the particles that touched something felt a force: kick just those
/// (v + 0 is v, so this is the dense update to the bit), clear just the accumulators the last
/// evaluation but one used, then drift everyone. Only the kicked velocities changed, so the
/// velocities' range grows by theirs alone (a pass over all is `refresh_velocity_range`).
fn sparse_kick_drift(p: &mut Particles, kick: f64, spin: f64, dt: f64, rotation: bool) {
    let mut range = p.velocity_range;
    for &i in &p.touched {
        let i = i as usize;
        p.velocities[i] += p.forces[i] * kick;
        range.include(&p.velocities[i]);
        if rotation {
            p.spins[i] += p.torques[i] * spin;
        }
    }
    p.velocity_range = range;
    for &i in &p.stale_touched {
        p.next_forces[i as usize] = Vec3::zeros();
        p.next_torques[i as usize] = Vec3::zeros();
    }
    let parallel = chunked(p.len());
    let (x, v) = (flat_mut(&mut p.positions), flat(&p.velocities));
    if parallel {
        use rayon::prelude::*;
        x.par_chunks_mut(PARTICLE_CHUNK)
            .zip(v.par_chunks(PARTICLE_CHUNK))
            .for_each(|(x, v)| kernels::drift(x, v, dt));
    } else {
        kernels::drift(x, v, dt);
    }
}

/// `kick_drift` where grains differ: each kicked by its own dt/m and dt/I, every one (the
/// sparse pass's touched ones only, without gravity), its accumulators reset to its weight.
fn grains_kick_drift(p: &mut Particles, g: &PerGrain, dt: f64, rotation: bool) {
    let (sparse, n) = (p.sparse(), p.len());
    let mut range = match sparse {
        true => p.velocity_range,
        false => VelocityRange::EMPTY,
    };
    let mut kick = |i: usize| {
        p.velocities[i] += p.forces[i] * g.kick[i];
        if rotation {
            p.spins[i] += p.torques[i] * g.spin[i];
        }
        range.include(&p.velocities[i]);
    };
    if sparse {
        for &i in &p.touched {
            kick(i as usize);
        }
        for &i in &p.stale_touched {
            p.next_forces[i as usize] = Vec3::zeros();
            p.next_torques[i as usize] = Vec3::zeros();
        }
    } else {
        for i in 0..n {
            kick(i);
        }
        for i in 0..n {
            p.next_forces[i] = p.gravity * g.mass[i];
            p.next_torques[i] = Vec3::zeros();
        }
    }
    for (x, v) in p.positions.iter_mut().zip(&p.velocities) {
        *x += v * dt;
    }
    p.velocity_range = range;
}

/// Sets the velocities' range to their range now.
pub(crate) fn refresh_velocity_range(p: &mut Particles) {
    p.velocity_range = kernels::velocity_range(flat(&p.velocities));
}

/// Every particle kicked, drifted, its accumulators reset to its weight.
fn dense_kick_drift(p: &mut Particles, kick: f64, spin: f64, dt: f64, rotation: bool) {
    let parallel = chunked(p.len());
    let (x, v, f) = (
        flat_mut(&mut p.positions),
        flat_mut(&mut p.velocities),
        flat(&p.forces),
    );
    let range = if parallel {
        use rayon::prelude::*;
        x.par_chunks_mut(PARTICLE_CHUNK)
            .zip(v.par_chunks_mut(PARTICLE_CHUNK))
            .zip(f.par_chunks(PARTICLE_CHUNK))
            .map(|((x, v), f)| kernels::kick_drift(x, v, f, kick, dt))
            .reduce(|| VelocityRange::EMPTY, VelocityRange::union)
    } else {
        kernels::kick_drift(x, v, f, kick, dt)
    };
    p.next_forces.fill(p.weight);
    p.velocity_range = range;
    if rotation {
        kernels::kick(flat_mut(&mut p.spins), flat(&p.torques), spin);
        flat_mut(&mut p.next_torques).fill(0.0);
    }
}

/// The per-particle streaming loops, compiled twice: for the baseline target and for AVX2 (no
/// FMA, so both give the same bits), picked at run time.
mod kernels {
    use super::VelocityRange;
    use crate::Vec3;

    #[inline(always)]
    fn kick_drift_body(x: &mut [f64], v: &mut [f64], f: &[f64], kick: f64, dt: f64) {
        let n = v.len();
        let (x, f) = (&mut x[..n], &f[..n]);
        for k in 0..n {
            v[k] += f[k] * kick;
            x[k] += v[k] * dt;
        }
    }

    #[inline(always)]
    fn drift_body(x: &mut [f64], v: &[f64], dt: f64) {
        let x = &mut x[..v.len()];
        for k in 0..v.len() {
            x[k] += v[k] * dt;
        }
    }

    #[inline(always)]
    fn velocity_range_body(v: &[f64]) -> VelocityRange {
        let mut range = VelocityRange::EMPTY;
        for c in v.chunks_exact(3) {
            range.include(&Vec3::new(c[0], c[1], c[2]));
        }
        range
    }

    // four particles (three vectors) at a time: lane l of the j-th vector holds component
    // (4 j + l) mod 3; a NaN never widens the range (max_pd and min_pd return their second
    // operand then), as in the body
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn velocity_range_avx2(v: &[f64]) -> VelocityRange {
        use std::arch::x86_64::*;
        let mut hi = [_mm256_set1_pd(f64::NEG_INFINITY); 3];
        let mut lo = [_mm256_set1_pd(f64::INFINITY); 3];
        let chunks = v.chunks_exact(12);
        let rest = chunks.remainder();
        for c in chunks {
            for j in 0..3 {
                // SAFETY: c holds 12 values, so 4 j + 3 < 12
                let a = unsafe { _mm256_loadu_pd(c.as_ptr().add(4 * j)) };
                hi[j] = _mm256_max_pd(a, hi[j]);
                lo[j] = _mm256_min_pd(a, lo[j]);
            }
        }
        let (mut his, mut los) = ([0.0; 12], [0.0; 12]);
        for j in 0..3 {
            // SAFETY: each holds twelve f64, so 4 j + 3 < 12
            unsafe {
                _mm256_storeu_pd(his.as_mut_ptr().add(4 * j), hi[j]);
                _mm256_storeu_pd(los.as_mut_ptr().add(4 * j), lo[j]);
            }
        }
        let mut range = velocity_range_body(rest);
        for e in 0..12 {
            let k = e % 3;
            range.hi[k] = range.hi[k].max(his[e]);
            range.lo[k] = range.lo[k].min(los[e]);
        }
        range
    }

    /// The range of each component of the velocities `v` (x, y, z, x, ...).
    pub fn velocity_range(v: &[f64]) -> VelocityRange {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { velocity_range_avx2(v) };
        }
        velocity_range_body(v)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn drift_avx2(x: &mut [f64], v: &[f64], dt: f64) {
        drift_body(x, v, dt)
    }

    /// x += v dt.
    pub fn drift(x: &mut [f64], v: &[f64], dt: f64) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { drift_avx2(x, v, dt) };
        }
        drift_body(x, v, dt)
    }

    #[inline(always)]
    fn kick_body(v: &mut [f64], f: &[f64], kick: f64) {
        let f = &f[..v.len()];
        for k in 0..v.len() {
            v[k] += f[k] * kick;
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn kick_drift_avx2(
        x: &mut [f64],
        v: &mut [f64],
        f: &[f64],
        kick: f64,
        dt: f64,
    ) -> VelocityRange {
        kick_drift_body(x, v, f, kick, dt);
        // SAFETY: this function's caller checked AVX2
        unsafe { velocity_range_avx2(v) }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn kick_avx2(v: &mut [f64], f: &[f64], kick: f64) {
        kick_body(v, f, kick)
    }

    /// v += f kick; x += v dt; returns the range of the velocities.
    pub fn kick_drift(
        x: &mut [f64],
        v: &mut [f64],
        f: &[f64],
        kick: f64,
        dt: f64,
    ) -> VelocityRange {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { kick_drift_avx2(x, v, f, kick, dt) };
        }
        kick_drift_body(x, v, f, kick, dt);
        velocity_range_body(v)
    }

    /// v += f kick.
    pub fn kick(v: &mut [f64], f: &[f64], kick: f64) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { kick_avx2(v, f, kick) };
        }
        kick_body(v, f, kick)
    }

    #[cfg(test)]
    mod tests {
        use super::super::VelocityRange;

        #[test]
        fn the_velocities_range_is_found_whatever_the_length_and_nan_never_widens_it() {
            for n in [0, 1, 3, 4, 5, 8, 13, 507] {
                let mut v: Vec<f64> = (0..3 * n)
                    .map(|k| ((k * 37) % 101) as f64 - 50.0 + (k % 3) as f64 * 7.0)
                    .collect();
                let mut want = VelocityRange::EMPTY;
                for c in v.chunks_exact(3) {
                    for (k, &x) in c.iter().enumerate() {
                        want.lo[k] = want.lo[k].min(x);
                        want.hi[k] = want.hi[k].max(x);
                    }
                }
                assert_eq!(super::velocity_range(&v), want, "n = {n}");
                assert_eq!(super::velocity_range_body(&v), want, "n = {n}");
                if n > 4 {
                    v[7] = f64::NAN;
                    v[3 * n - 2] = -1e3;
                    v[3 * n - 3] = 1e3;
                    let got = super::velocity_range(&v);
                    assert_eq!((got.lo[1], got.hi[0]), (-1e3, 1e3), "n = {n}");
                    assert!(
                        got.lo.iter().chain(&got.hi).all(|x| x.is_finite()),
                        "n = {n}"
                    );
                    assert_eq!(got, super::velocity_range_body(&v), "n = {n}");
                }
            }
        }
    }
}
