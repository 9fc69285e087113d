//! The simulator's step allocates nothing: a counting global allocator proves it, with the
//! robot standing on its sole corners (implicit contacts) and in free flight (Runge-Kutta).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use pfc_sim::scenario::Scenario;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|c| c.get());
    f();
    ALLOCATIONS.with(|c| c.get()) - before
}

#[test]
fn simulator_steps_do_not_allocate() {
    let scenario = Scenario::load("wall").unwrap();
    let (mut sim, q, v) = scenario.build().unwrap();
    let tau = vec![0.5; sim.model().nv - 6];
    sim.set_torque(&tau).unwrap();
    sim.step().unwrap(); // warm up
    let standing = allocations_during(|| {
        for _ in 0..200 {
            sim.step().unwrap();
            std::hint::black_box(sim.wrench(0));
        }
    });
    assert_eq!(standing, 0, "standing: {standing} allocations");
    // Lift the robot: free flight.
    let mut q_air = q.clone();
    q_air[2] += 1.0;
    sim.set_state(&q_air, &v, 0.0).unwrap();
    let flying = allocations_during(|| {
        for _ in 0..200 {
            sim.step().unwrap();
        }
    });
    assert_eq!(flying, 0, "free flight: {flying} allocations");
}
