//! How the contact kernel reads and writes its arrays: [`Checked`] indexing (the safe
//! reference) or [`Unchecked`] indexing (the fast path of the bed–bed loop), behind one
//! [`Lookup`] trait so that both run the very same arithmetic, in the same order, and give
//! the same bits; and the bed–bed loop's arithmetic four pairs at a time in AVX2 (`simd`),
//! again to the same bits (tests/kernel.rs holds all three to it).
//!
//! This is the one module of the crate allowed `unsafe` code. Its invariant: [`Unchecked`] and
//! the AVX2 kernel are used only by the bed–bed loop of [`super::bed_blocks::BedBlocks::bed_pairs`], on a pair list
//! that [`super::bed_blocks::BedBlocks::index`] validated when it was built (row starts
//! non-decreasing from 0 to the number of pairs, every partner after its row and inside the
//! bed), with the bed's arrays at least as long as its rows and accumulators that cover every
//! disc a block writes. Every index it is given is then in bounds, which each access also
//! checks with a `debug_assert!` (the tests' `ci` profile turns them on).

use serde::{Deserialize, Serialize};

#[cfg(target_arch = "x86_64")]
pub(crate) mod simd;

/// Which code the bed–bed loop runs (the same bits with each).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Kernel {
    /// Scalar, bounds-checked indexing: the reference.
    Checked,
    /// Scalar, unchecked indexing on a validated pair list.
    Unchecked,
    /// Four pairs at a time in AVX2 on a validated pair list (the default), where the CPU
    /// has AVX2 and no disc sleeps; otherwise [`Kernel::Unchecked`].
    #[default]
    Simd,
}

impl Kernel {
    /// Every kernel, the reference first.
    pub const ALL: [Kernel; 3] = [Kernel::Checked, Kernel::Unchecked, Kernel::Simd];

    /// The kernel's name on command lines and in reports (`checked`, `unchecked`, `simd`).
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Checked => "checked",
            Kernel::Unchecked => "unchecked",
            Kernel::Simd => "simd",
        }
    }

    /// The kernel called `name` (see [`Kernel::name`]).
    pub fn from_name(name: &str) -> Option<Kernel> {
        Kernel::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Whether this CPU can run [`Kernel::Simd`].
pub fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return simd::available();
    #[cfg(not(target_arch = "x86_64"))]
    return false;
}

/// Element access of the kernel's slices.
pub(crate) trait Lookup: Copy + Send + Sync {
    /// `s[i]`.
    fn at<T: Copy>(self, s: &[T], i: usize) -> T;
    /// `&mut s[i]`.
    fn at_mut<T>(self, s: &mut [T], i: usize) -> &mut T;
}

/// Bounds-checked access (panics out of bounds).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Checked;

impl Lookup for Checked {
    #[inline(always)]
    fn at<T: Copy>(self, s: &[T], i: usize) -> T {
        s[i]
    }

    #[inline(always)]
    fn at_mut<T>(self, s: &mut [T], i: usize) -> &mut T {
        &mut s[i]
    }
}

/// Unchecked access, for the validated bed–bed loop only (see the module invariant).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Unchecked(());

impl Unchecked {
    /// The token of the module invariant: made only where it is established
    /// (`BedBlocks::bed_pairs`, on a list `BedBlocks::index` validated).
    pub(crate) fn for_validated_pair_list() -> Self {
        Self(())
    }
}

impl Lookup for Unchecked {
    #[inline(always)]
    fn at<T: Copy>(self, s: &[T], i: usize) -> T {
        debug_assert!(i < s.len(), "kernel index {i} out of bounds ({})", s.len());
        // SAFETY: `i < s.len()` by the module invariant: indices come from a pair list that
        // `BedBlocks::index` validated and arrays that `BedBlocks::bed_pairs` checked against it.
        unsafe { *s.get_unchecked(i) }
    }

    #[inline(always)]
    fn at_mut<T>(self, s: &mut [T], i: usize) -> &mut T {
        debug_assert!(i < s.len(), "kernel index {i} out of bounds ({})", s.len());
        // SAFETY: as in `at`: `i < s.len()` by the module invariant.
        unsafe { s.get_unchecked_mut(i) }
    }
}
