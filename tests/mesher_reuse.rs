//! A `Mesher` meshing a batch into one `Mesh` reuses its buffers: counted by this test
//! binary's global allocator.

use std::alloc::{GlobalAlloc, Layout as AllocLayout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

use mortonmesh::{Mesh, Mesher, MesherOptions, Threads};

/// The system allocator, counting the bytes it hands out.
struct Counting;

static ALLOCATED: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: AllocLayout) -> *mut u8 {
        ALLOCATED.fetch_add(l.size(), Relaxed);
        // SAFETY: the caller's contract is passed on.
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: AllocLayout) -> *mut u8 {
        ALLOCATED.fetch_add(l.size(), Relaxed);
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: AllocLayout, new: usize) -> *mut u8 {
        ALLOCATED.fetch_add(new, Relaxed);
        // SAFETY: as above.
        unsafe { System.realloc(p, l, new) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: AllocLayout) {
        // SAFETY: as above.
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocated_by(f: impl FnOnce()) -> usize {
    let before = ALLOCATED.load(Relaxed);
    f();
    ALLOCATED.load(Relaxed) - before
}

#[test]
fn a_batch_into_one_mesh_reuses_the_buffers() {
    // A few hundred thousand leaves, so every buffer is large.
    let layout = mortonmesh::board(10, 300, 5);
    let opts = MesherOptions {
        threads: Threads::Count(2),
        ..MesherOptions::default()
    };
    let mut mesher = Mesher::new(opts).unwrap();
    let mut mesh = Mesh::default();
    let first = allocated_by(|| mesher.mesh_into(&layout, &mut mesh).unwrap());
    let fresh = mesh.clone();
    let again = allocated_by(|| mesher.mesh_into(&layout, &mut mesh).unwrap());
    assert_eq!(mesh, fresh);
    assert_eq!(mesh, mesher.mesh(&layout).unwrap());
    // The output, the balanced leaves and the mesh pass's buffers are reused; the rest is made
    // afresh on purpose (the unbalanced tree, the build's blocks, the balance's sets, the
    // unsorted records: kept, they would raise the peak memory). So the second call saves at
    // least the output and something more (the working buffers): with either made afresh, the
    // saving would be at most the output.
    let output = 8 * mesh.vertices.capacity()
        + 4 * (mesh.triangles.capacity()
            + mesh.regions.capacity()
            + mesh.boundary_edges.capacity()
            + mesh.boundary_tags.capacity()
            + mesh.leaf_offsets.capacity());
    assert!(output > 8 << 20, "{output} bytes of output");
    let saved = first.saturating_sub(again);
    assert!(
        saved > output + output / 4,
        "first call {first} bytes, second {again}, output {output}"
    );
}
