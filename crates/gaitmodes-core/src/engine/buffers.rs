//! The output buffers: allocated untouched, offered huge pages, filled with NaN
//! where they are first touched.

use super::*;

/// An uninitialised output array, its pages not yet touched. A large one is
/// offered to the kernel for transparent huge pages: first-touching 4 KiB
/// pages one fault at a time costs about 0.7 ms per MiB here (2.7 µs a
/// fault), a fifth of a 2000-step run of 4096 trajectories with their event
/// buffers; in 2 MiB pages it is the time to zero them. Where the kernel does
/// not honour the advice (or is not Linux), nothing changes.
pub(super) fn output_array(shape: (usize, usize, usize)) -> Array3<MaybeUninit<f64>> {
    let len = shape.0 * shape.1 * shape.2;
    let mut v: Vec<MaybeUninit<f64>> = Vec::with_capacity(len);
    // SAFETY: MaybeUninit elements need no initialisation.
    unsafe { v.set_len(len) };
    advise_huge_pages(&mut v);
    Array3::from_shape_vec(shape, v).expect("the length is the shape's product")
}

/// Ask the kernel to back `buf` with transparent huge pages (advice only).
#[cfg(target_os = "linux")]
pub(super) fn advise_huge_pages(buf: &mut [MaybeUninit<f64>]) {
    const HUGE: usize = 2 << 20;
    const PAGE: usize = 4096;
    let bytes = std::mem::size_of_val(buf);
    if bytes < 2 * HUGE {
        return;
    }
    // madvise wants a page-aligned start; the kernel uses huge pages for the
    // 2 MiB-aligned parts of the range.
    let start = buf.as_mut_ptr() as usize;
    let aligned = start.next_multiple_of(PAGE);
    let len = (bytes - (aligned - start)) / PAGE * PAGE;
    // SAFETY: the range lies inside `buf`, which this function borrows; the
    // advice changes how its pages are backed, never their contents.
    unsafe {
        libc::madvise(aligned as *mut libc::c_void, len, libc::MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
pub(super) fn advise_huge_pages(_: &mut [MaybeUninit<f64>]) {}

/// Fill a chunk of an uninitialised standard-layout array with NaN and view
/// it as `f64`.
pub(super) fn nan_filled(mut v: ArrayViewMut3<'_, MaybeUninit<f64>>) -> ArrayViewMut3<'_, f64> {
    v.fill(MaybeUninit::new(f64::NAN));
    let shape = v.raw_dim();
    assert!(v.is_standard_layout());
    // SAFETY: every element was just initialised; the view keeps the chunk's
    // shape, its standard (C) strides, its pointer and its borrow.
    unsafe { ArrayViewMut3::from_shape_ptr(shape, v.as_mut_ptr().cast::<f64>()) }
}

/// One row per trajectory of a fixed-size field of its summary.
pub(super) fn stack<T: Copy + Default, const N: usize>(
    summaries: &Array1<Summary>,
    field: impl Fn(&Summary) -> [T; N],
) -> Array2<T> {
    let mut out = Array2::from_elem((summaries.len(), N), T::default());
    for (mut row, s) in out.outer_iter_mut().zip(summaries.iter()) {
        row.iter_mut().zip(field(s)).for_each(|(a, v)| *a = v);
    }
    out
}
