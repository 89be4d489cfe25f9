//! The collision queries run in optimizer hot loops: they must not allocate. A counting
//! global allocator (this test binary only) checks it for clear, touching and penetrating
//! configurations against walls, obstacles, the floor and the platform.

use mmplan::job::{Job, JobLimits};
use mmplan::kinematics::forward_kinematics;
use mmplan::math::world_from_platform;
use nalgebra::{Vector3, Vector6};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::FRAC_PI_2;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

#[test]
fn platform_and_arm_queries_do_not_allocate() {
    let path = format!("{}/examples/thesis-case6.json", env!("CARGO_MANIFEST_DIR"));
    let job = Job::from_json_str(
        &std::fs::read_to_string(path).unwrap(),
        &JobLimits::default(),
    )
    .unwrap();
    let world = job.collision_world();
    let model = job.robot();
    let mut data = model.create_data();
    let poses = [
        Vector3::new(-0.5, 3.0, FRAC_PI_2), // clear
        Vector3::new(2.5, 2.3, 0.4),        // platform in obstacle 1
        Vector3::new(2.8, 0.0, 0.0),        // platform in the x_max wall
        Vector3::new(0.6, 3.89, 0.0),       // arm into the y_max wall
    ];
    let arms = [
        model.q_rest,
        Vector6::new(FRAC_PI_2, 0.0, FRAC_PI_2, 0.0, 0.0, 0.0),
        Vector6::new(-FRAC_PI_2, 0.0, FRAC_PI_2, 0.0, FRAC_PI_2, 0.0),
        Vector6::new(FRAC_PI_2, 0.4, FRAC_PI_2, 0.0, 1.17, 0.0),
    ];
    let mut deepest = 0.0f64;
    let before = allocations();
    for platform in &poses {
        for q in &arms {
            forward_kinematics(model, &mut data, platform, q);
            let p = world.platform_penetration(model, &world_from_platform(platform));
            let a = world.arm_penetration(model, &data);
            let r = world.robot_penetration(model, &data);
            deepest = deepest.max(p.depth_m).max(a.depth_m).max(r.depth_m);
        }
    }
    let used = allocations() - before;
    assert_eq!(used, 0, "collision queries allocated {used} times");
    assert!(deepest > 0.0, "the configurations include collisions");
    // The counter does see allocations.
    let v: Vec<u8> = Vec::with_capacity(16);
    assert_eq!(allocations(), before + 1);
    drop(v);
}
