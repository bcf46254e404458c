//! Sines and cosines of all of a chain's joint angles at once.
//!
//! Forward kinematics needs (sin θ, cos θ) of every revolute joint, and one call of the C
//! library's `sincos` per joint is half of its cost (≈ 8 ns each where the rest of a 6-joint
//! evaluation takes ≈ 40 ns, on a 2-vCPU Intel Xeon VM, 2026-12-15). On a CPU with AVX2 and
//! FMA, four angles go through one vectorised evaluation instead: the classic reduction by
//! π/2 and minimax polynomials on [−π/4, π/4] (Cephes's coefficients), accurate to about one
//! unit in the last place, like the C library. Angles beyond [`REDUCED_RANGE`], and NaN or ±∞, take
//! the C library's path, so the result is always defined and never less accurate than it.

/// Angles (rad) the vector path reduces: far beyond any joint's range, and small enough that
/// the two-part π/2 below leaves a reduction error ≲ 1e-27 (|q| · 1e-33, q the quadrant).
const REDUCED_RANGE: f64 = 1e5;

/// How many angles one vector evaluation takes; slices passed to [`sin_cos`] are padded to a
/// multiple of it.
pub(crate) const LANES: usize = 4;

/// `sines[i], cosines[i] = sin(angles[i]), cos(angles[i])`. The three slices have the same
/// length, a multiple of [`LANES`] (the padding is computed like any other angle).
pub(crate) fn sin_cos(angles: &[f64], sines: &mut [f64], cosines: &mut [f64]) {
    debug_assert!(angles.len().is_multiple_of(LANES));
    debug_assert!(sines.len() == angles.len() && cosines.len() == angles.len());
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU (and the OS) support AVX2 and FMA, checked just above: the one
        // requirement of `vector::sin_cos`.
        unsafe { vector::sin_cos(angles, sines, cosines) };
        return;
    }
    scalar(angles, sines, cosines);
}

/// The C library's `sincos`, one angle at a time.
fn scalar(angles: &[f64], sines: &mut [f64], cosines: &mut [f64]) {
    for ((angle, sine), cosine) in angles.iter().zip(sines).zip(cosines) {
        (*sine, *cosine) = angle.sin_cos();
    }
}

#[cfg(target_arch = "x86_64")]
mod vector {
    use super::{scalar, LANES, REDUCED_RANGE};
    use std::arch::x86_64::*;

    /// π/2 as the sum of two doubles: `PI_2_HIGH` is π/2 rounded, `PI_2_LOW` what is left of
    /// it rounded (the rest is ≈ 1e-33).
    const PI_2_HIGH: f64 = std::f64::consts::FRAC_PI_2;
    const PI_2_LOW: f64 = 6.123_233_995_736_766e-17;

    /// sin r = r + r·z·S(z), z = r², |r| ≤ π/4 (Cephes `sincof`, highest power first).
    const SIN: [f64; 6] = [
        1.5896230157654656e-10,
        -2.5050747762857807e-08,
        2.7557313621385722e-06,
        -0.0001984126982958954,
        0.008333333333322118,
        -0.1666666666666663,
    ];
    /// cos r = 1 − z/2 + z²·C(z) (Cephes `coscof`, highest power first).
    const COS: [f64; 6] = [
        -1.1358536521387682e-11,
        2.087570084197473e-09,
        -2.755731417929674e-07,
        2.4801587288851704e-05,
        -0.0013888888888873056,
        0.041666666666666595,
    ];

    /// [`super::sin_cos`] four angles at a time; a group with an angle outside the reduced
    /// range (or not finite) goes to the C library instead.
    #[target_feature(enable = "avx2,fma")]
    pub(super) fn sin_cos(angles: &[f64], sines: &mut [f64], cosines: &mut [f64]) {
        let groups = angles
            .chunks_exact(LANES)
            .zip(sines.chunks_exact_mut(LANES))
            .zip(cosines.chunks_exact_mut(LANES));
        for ((angle, sine), cosine) in groups {
            // SAFETY: each chunk holds exactly LANES = 4 doubles, what one unaligned 256-bit
            // load or store reads or writes.
            unsafe {
                let x = _mm256_loadu_pd(angle.as_ptr());
                if !in_reduced_range(x) {
                    scalar(angle, sine, cosine);
                    continue;
                }
                let (s, c) = sin_cos4(x);
                _mm256_storeu_pd(sine.as_mut_ptr(), s);
                _mm256_storeu_pd(cosine.as_mut_ptr(), c);
            }
        }
    }

    /// Whether every lane of `x` is within ±[`REDUCED_RANGE`] (false for NaN).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn in_reduced_range(x: __m256d) -> bool {
        let magnitude = _mm256_andnot_pd(_mm256_set1_pd(-0.0), x);
        let inside = _mm256_cmp_pd::<_CMP_LE_OQ>(magnitude, _mm256_set1_pd(REDUCED_RANGE));
        _mm256_movemask_pd(inside) == 0b1111
    }

    /// (sin x, cos x) of four angles in the reduced range. x = q·π/2 + r with q the nearest
    /// integer to x·2/π and |r| ≤ π/4 (a little more from rounding, well inside the
    /// polynomials' accuracy); FMA forms x − q·π/2 with one rounding per part. Then by the
    /// quadrant q mod 4: (sin, cos) = (s, c), (c, −s), (−s, −c), (−c, s).
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn sin_cos4(x: __m256d) -> (__m256d, __m256d) {
        let quadrant = _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(
            _mm256_mul_pd(x, _mm256_set1_pd(std::f64::consts::FRAC_2_PI)),
        );
        let r = _mm256_fnmadd_pd(quadrant, _mm256_set1_pd(PI_2_HIGH), x);
        let r = _mm256_fnmadd_pd(quadrant, _mm256_set1_pd(PI_2_LOW), r);
        let z = _mm256_mul_pd(r, r);
        let s = _mm256_fmadd_pd(_mm256_mul_pd(r, z), horner(z, &SIN), r);
        let half_z = _mm256_mul_pd(z, _mm256_set1_pd(0.5));
        let c = _mm256_fmadd_pd(
            _mm256_mul_pd(z, z),
            horner(z, &COS),
            _mm256_sub_pd(_mm256_set1_pd(1.0), half_z),
        );
        // The quadrant's low bits, moved to each lane's sign bit: bit 0 swaps s and c, bit 1
        // negates the sine, bit 1 of q + 1 the cosine.
        let q = _mm256_cvtepi32_epi64(_mm256_cvtpd_epi32(quadrant));
        let swap = _mm256_castsi256_pd(_mm256_slli_epi64::<63>(q));
        let sign = _mm256_set1_pd(-0.0);
        let sine_sign = _mm256_and_pd(_mm256_castsi256_pd(_mm256_slli_epi64::<62>(q)), sign);
        let next = _mm256_add_epi64(q, _mm256_set1_epi64x(1));
        let cosine_sign = _mm256_and_pd(_mm256_castsi256_pd(_mm256_slli_epi64::<62>(next)), sign);
        let sine = _mm256_xor_pd(_mm256_blendv_pd(s, c, swap), sine_sign);
        let cosine = _mm256_xor_pd(_mm256_blendv_pd(c, s, swap), cosine_sign);
        (sine, cosine)
    }

    /// Σ pᵢ z^(5−i), highest power first.
    #[inline]
    #[target_feature(enable = "avx2,fma")]
    fn horner(z: __m256d, p: &[f64; 6]) -> __m256d {
        p[1..]
            .iter()
            .fold(_mm256_set1_pd(p[0]), |sum, &coefficient| {
                _mm256_fmadd_pd(sum, z, _mm256_set1_pd(coefficient))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs [`sin_cos`] over `angles` (padded) and checks every result against the C library:
    /// within `ulps` units of 2⁻⁵³ (absolute: the results are at most 1, and the C library is
    /// itself within about one unit of the true value).
    fn check(angles: &[f64], ulps: f64) {
        let mut padded = angles.to_vec();
        padded.resize(angles.len().next_multiple_of(LANES), 0.0);
        let (mut sines, mut cosines) = (vec![0.0; padded.len()], vec![0.0; padded.len()]);
        sin_cos(&padded, &mut sines, &mut cosines);
        let tolerance = ulps * f64::EPSILON / 2.0;
        for (i, &x) in angles.iter().enumerate() {
            let (s, c) = x.sin_cos();
            if !x.is_finite() {
                assert!(sines[i].is_nan() && cosines[i].is_nan(), "x = {x}");
                continue;
            }
            assert!(
                (sines[i] - s).abs() <= tolerance,
                "sin {x:e}: {} vs {s}",
                sines[i]
            );
            assert!(
                (cosines[i] - c).abs() <= tolerance,
                "cos {x:e}: {} vs {c}",
                cosines[i]
            );
        }
    }

    /// A dense sweep of the joint range and beyond, the quadrant boundaries (odd multiples of
    /// π/4, where the reduction switches polynomials and signs) and exact multiples of π/2.
    #[test]
    fn agrees_with_the_c_library_over_joint_ranges() {
        let sweep: Vec<f64> = (-200_000..=200_000)
            .map(|i| f64::from(i) * 5e-5 + 1e-9 * f64::from(i % 7))
            .collect();
        check(&sweep, 2.0);
        let boundaries: Vec<f64> = (-400..=400)
            .flat_map(|k| {
                let x = f64::from(k) * std::f64::consts::FRAC_PI_4;
                [x, x.next_up(), x.next_down(), 2.0 * x]
            })
            .collect();
        check(&boundaries, 2.0);
    }

    /// Large angles up to the end of the reduced range, and tiny ones (relative accuracy
    /// matters there: sin x ≈ x).
    #[test]
    fn large_and_tiny_angles() {
        let large: Vec<f64> = (0..20_000)
            .map(|i| REDUCED_RANGE * (f64::from(i) / 20_000.0 - 0.5) * 2.0)
            .collect();
        check(&large, 2.0);
        let tiny = [1e-300, -1e-200, 1e-20, 3e-9, -7e-5, 0.0, -0.0];
        let mut padded = tiny.to_vec();
        padded.push(0.0);
        let (mut sines, mut cosines) = ([0.0; 8], [0.0; 8]);
        sin_cos(&padded, &mut sines, &mut cosines);
        for (i, x) in tiny.iter().enumerate() {
            let (s, c) = x.sin_cos();
            assert!((sines[i] - s).abs() <= f64::EPSILON * s.abs(), "sin {x:e}");
            assert!((cosines[i] - c).abs() <= f64::EPSILON, "cos {x:e}");
        }
    }

    /// A group with an angle beyond the reduced range, or NaN or ±∞, goes to the C library
    /// whole: its finite angles still get correct values, the others NaN.
    #[test]
    fn out_of_range_and_non_finite_angles_take_the_c_library() {
        check(&[0.5, 3e5, -1.0, 2.0], 0.0);
        check(&[0.5, f64::NAN, 1e300, -1.0], 0.0);
        check(&[f64::INFINITY, 0.1, f64::NEG_INFINITY, 0.2, 0.3], 2.0);
    }
}
