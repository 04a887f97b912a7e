//! Criterion benchmark of the impact stepper on the reference scene: the paper preset's bed
//! (prepared once, deterministically, seed 1), a 35 m/s impact at the paper's dt, single
//! thread, no recording. One iteration = 1000 steps from launch.
//!
//! `cargo bench --bench stepper`

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use plunge::run::Impact;
use plunge::scene::Scene;

const STEPS: u64 = 1000;

fn impact_stepper(c: &mut Criterion) {
    let scene = Scene::preset("paper").expect("paper preset");
    let bed = plunge::bed::prepare(&scene, &Default::default(), |_, _| {}).expect("bed").state();
    let start = Impact::launch(&scene, &bed);
    let mut group = c.benchmark_group("impact_stepper");
    group.sample_size(10);
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function("paper/35mps/paper_dt", |b| {
        b.iter_batched(
            || start.clone(),
            |mut s| {
                for _ in 0..STEPS {
                    s.stepper.step(&mut s.world, &mut ()).expect("step");
                }
                s.world.step
            },
            BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, impact_stepper);
criterion_main!(benches);
