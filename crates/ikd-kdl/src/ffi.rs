//! The shim's C entry points (`shim/kdl_shim.cpp`) and an owning handle over them.

use crate::{Segment, SegmentKind};
use std::ffi::{c_double, c_int, c_uint, c_void};

extern "C" {
    fn ikd_kdl_new(
        n: usize,
        types: *const c_int,
        frames: *const c_double,
        axes: *const c_double,
        eps: c_double,
        lambda: c_double,
    ) -> *mut c_void;
    fn ikd_kdl_joints(handle: *const c_void) -> c_uint;
    fn ikd_kdl_cart_to_jnt(
        handle: *mut c_void,
        q: *const c_double,
        twist: *const c_double,
        qdot: *mut c_double,
    ) -> c_int;
    fn ikd_kdl_jacobian(handle: *mut c_void, q: *const c_double, jac: *mut c_double) -> c_int;
    fn ikd_kdl_tip(handle: *mut c_void, q: *const c_double, frame: *mut c_double) -> c_int;
    fn ikd_kdl_free(handle: *mut c_void);
}

/// A live KDL chain and its solvers, freed on drop. Callers pass slices of the chain's joint
/// count (checked by `Kdl`): the shim reads and writes exactly that many values.
pub(crate) struct Handle(*mut c_void);

impl Handle {
    pub(crate) fn new(segments: &[Segment], eps: f64, lambda: f64) -> Option<Self> {
        let types: Vec<c_int> = segments
            .iter()
            .map(|s| match s.kind {
                SegmentKind::Fixed => 0,
                SegmentKind::Revolute => 1,
                SegmentKind::Prismatic => 2,
            })
            .collect();
        let frames: Vec<f64> = segments
            .iter()
            .flat_map(|s| {
                s.position
                    .into_iter()
                    .chain(s.rotation.into_iter().flatten())
            })
            .collect();
        let axes: Vec<f64> = segments.iter().flat_map(|s| s.axis).collect();
        // SAFETY: the three arrays hold n, 12 n and 3 n values, as the shim reads them.
        let handle = unsafe {
            ikd_kdl_new(
                segments.len(),
                types.as_ptr(),
                frames.as_ptr(),
                axes.as_ptr(),
                eps,
                lambda,
            )
        };
        if handle.is_null() {
            return None;
        }
        let handle = Self(handle);
        // SAFETY: a live handle.
        let joints = unsafe { ikd_kdl_joints(handle.0) } as usize;
        let expected = segments
            .iter()
            .filter(|s| s.kind != SegmentKind::Fixed)
            .count();
        (joints == expected).then_some(handle)
    }

    pub(crate) fn cart_to_jnt(&mut self, q: &[f64], twist: &[f64; 6], qdot: &mut [f64]) -> i32 {
        // SAFETY: q and qdot hold the chain's joint count (checked by the caller), twist six.
        unsafe { ikd_kdl_cart_to_jnt(self.0, q.as_ptr(), twist.as_ptr(), qdot.as_mut_ptr()) }
    }

    pub(crate) fn jacobian(&mut self, q: &[f64], out: &mut [f64]) -> i32 {
        // SAFETY: q holds n values and out 6 n (checked by the caller).
        unsafe { ikd_kdl_jacobian(self.0, q.as_ptr(), out.as_mut_ptr()) }
    }

    pub(crate) fn tip(&mut self, q: &[f64], frame: &mut [f64; 12]) -> i32 {
        // SAFETY: q holds n values (checked by the caller), frame 12.
        unsafe { ikd_kdl_tip(self.0, q.as_ptr(), frame.as_mut_ptr()) }
    }
}

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: made by ikd_kdl_new, freed once.
        unsafe { ikd_kdl_free(self.0) }
    }
}
