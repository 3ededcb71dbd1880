//! Decision latency: one lookahead over all 81 actions (predict, batch, one forward, score),
//! single-threaded libtorch, for 1, 5, 10, 20 and 50 humans, for CAM-RL and the baselines.
//!
//! Run: `cargo bench --bench decision -- --warm-up-time 1 --measurement-time 3`. Criterion's
//! median (p50) is in `target/criterion/<group>/<id>/new/estimates.json`.
//!
//! Also measured, for CAM-RL at 10 humans: `prepare` (the Rust side alone: propagation,
//! rewards, joint states) and `forward` (the network alone on a prebuilt 81-state batch).
//!
//! `CAMRL_BENCH_TABLE=1 cargo bench --bench decision` skips criterion and prints a table of
//! p50 / p90 wall-clock and thread CPU time per decision (2 000 decisions each), which tells a
//! busy shared machine (CPU ≈ wall, but both high) from a preempted run (wall ≫ CPU).

use camrl::geometry::Vec2;
use camrl::policy::nets::{build, NetConfig, NetKind, StateBatch, ValueNet};
use camrl::policy::{BatchBuilder, Lookahead, LookaheadConfig};
use camrl::sim::{AgentState, ObservableState, Observation};
use criterion::{criterion_group, BenchmarkId, Criterion};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::hint::black_box;
use tch::nn::{Module, VarStore, RNN};
use tch::{nn, Device, Kind, Tensor};

const HUMANS: [usize; 5] = [1, 5, 10, 20, 50];

/// The "first straightforward tch version" of DESIGN §9 (2.43 ms for 10 humans there), kept
/// as a yardstick: measured in the same run as the fused network, the ratio of the two is
/// meaningful even on a busy machine. Same maths as `CamRl`, built from tch's stock modules.
#[derive(Debug)]
struct NaiveCamRl {
    human_gru: nn::GRU,
    robot_gru: nn::GRU,
    psi_hr: nn::Sequential,
    chi_v: nn::Sequential,
}

impl NaiveCamRl {
    fn new(p: &nn::Path, h: i64) -> Self {
        let cfg = nn::RNNConfig {
            bidirectional: true,
            batch_first: true,
            ..Default::default()
        };
        let one = nn::RNNConfig {
            batch_first: true,
            ..Default::default()
        };
        let lin = |q: &nn::Path, i: i64, o: i64| nn::linear(q, i, o, Default::default());
        NaiveCamRl {
            human_gru: nn::gru(p / "human_gru", 7, h, cfg),
            robot_gru: nn::gru(p / "robot_gru", 5, 2 * h, one),
            psi_hr: nn::seq()
                .add(lin(&(p / "psi0"), 2 * h, 150))
                .add_fn(|x| x.relu())
                .add(lin(&(p / "psi1"), 150, 2 * h)),
            chi_v: nn::seq()
                .add(lin(&(p / "v0"), 4 * h, 150))
                .add_fn(|x| x.relu())
                .add(lin(&(p / "v1"), 150, 100))
                .add_fn(|x| x.relu())
                .add(lin(&(p / "v2"), 100, 100))
                .add_fn(|x| x.relu())
                .add(lin(&(p / "v3"), 100, 1)),
        }
    }
}

impl ValueNet for NaiveCamRl {
    fn kind(&self) -> NetKind {
        NetKind::CamRl
    }

    fn forward(&self, batch: &StateBatch) -> Tensor {
        let (h_o, _) = self.human_gru.seq(&batch.humans);
        let (r, _) = self.robot_gru.seq(&batch.robot.unsqueeze(1));
        let r_o = r.squeeze_dim(1);
        let kappa = h_o * r_o.unsqueeze(1);
        let beta = kappa.apply(&self.psi_hr);
        let pad = batch.mask.unsqueeze(-1).le(0.5);
        let alpha = kappa
            .masked_fill(&pad, f64::from(f32::MIN))
            .softmax(1, Kind::Float)
            * batch.mask.unsqueeze(-1);
        let lambda = (beta * alpha).sum_dim_intlist(1, false, Kind::Float);
        self.chi_v
            .forward(&Tensor::cat(&[lambda, r_o], 1))
            .squeeze_dim(-1)
    }
}

/// The networks of the table: name and constructor.
fn table_nets(vs: &VarStore) -> Vec<(&'static str, Box<dyn ValueNet>)> {
    let mut nets: Vec<(&'static str, Box<dyn ValueNet>)> = [
        NetKind::CamRl,
        NetKind::Sarl,
        NetKind::LstmRl,
        NetKind::Cadrl,
    ]
    .into_iter()
    .map(|kind| {
        (
            name(kind),
            build(&(vs.root() / name(kind)), &NetConfig::default_for(kind)),
        )
    })
    .collect();
    nets.insert(
        1,
        (
            "cam_rl_naive",
            Box::new(NaiveCamRl::new(&(vs.root() / "naive"), 50)),
        ),
    );
    nets
}

/// A robot crossing a circle of radius 8 m (fixed).
fn robot() -> AgentState {
    AgentState {
        position: Vec2::new(0.0, -8.0),
        velocity: Vec2::new(0.0, 0.8),
        radius: 0.3,
        goal: Vec2::new(0.0, 8.0),
        v_pref: 1.0,
        heading: 0.0,
    }
}

/// `n` humans at fixed pseudo-random positions within 8 m, speeds up to 1.5 m/s (seed 17).
fn crowd(n: usize) -> Vec<ObservableState> {
    let mut rng = StdRng::seed_from_u64(17);
    (0..n)
        .map(|_| ObservableState {
            position: Vec2::new(rng.random_range(-8.0..8.0), rng.random_range(-8.0..8.0)),
            velocity: Vec2::new(rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5)),
            radius: 0.3,
        })
        .collect()
}

fn name(kind: NetKind) -> &'static str {
    match kind {
        NetKind::CamRl => "cam_rl",
        NetKind::Sarl => "sarl",
        NetKind::LstmRl => "lstm_rl",
        NetKind::Cadrl => "cadrl",
    }
}

fn decision(c: &mut Criterion) {
    tch::set_num_threads(1);
    let robot = robot();
    let mut group = c.benchmark_group("decision_81_actions");
    tch::manual_seed(0);
    let vs = VarStore::new(Device::Cpu);
    for (label, net) in table_nets(&vs) {
        for n in HUMANS {
            let humans = crowd(n);
            let obs = Observation {
                robot: &robot,
                humans: &humans,
                time: 0.0,
                time_step: 0.25,
                next_humans: None,
                human_ids: None,
            };
            let mut engine = Lookahead::new(&LookaheadConfig::default()).expect("default config");
            group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
                b.iter(|| black_box(engine.evaluate(net.as_ref(), &obs).expect("decision")))
            });
        }
    }
    group.finish();
}

fn parts(c: &mut Criterion) {
    tch::set_num_threads(1);
    let robot = robot();
    let humans = crowd(10);
    let obs = Observation {
        robot: &robot,
        humans: &humans,
        time: 0.0,
        time_step: 0.25,
        next_humans: None,
        human_ids: None,
    };
    let mut group = c.benchmark_group("cam_rl_10_humans");
    let mut engine = Lookahead::new(&LookaheadConfig::default()).expect("default config");
    group.bench_function("prepare", |b| {
        b.iter(|| engine.prepare(&obs).expect("prepare"))
    });

    tch::manual_seed(0);
    let vs = VarStore::new(Device::Cpu);
    let net = build(&vs.root(), &NetConfig::default_for(NetKind::CamRl));
    let mut builder = BatchBuilder::new();
    builder.begin(humans.len());
    for _ in 0..81 {
        builder.push(&robot, &humans).expect("finite");
    }
    let batch = builder.to_batch();
    group.bench_function("forward", |b| {
        b.iter(|| tch::no_grad(|| black_box(net.forward(&batch))))
    });
    group.bench_function("forward_with_attention", |b| {
        b.iter(|| tch::no_grad(|| black_box(net.forward_with_attention(&batch))))
    });
    group.finish();
}

/// Thread CPU time, ns (Linux `CLOCK_THREAD_CPUTIME_ID`).
fn thread_cpu_ns() -> u64 {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut ts = Timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc == 0 {
        ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
    } else {
        0
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// The `CAMRL_BENCH_TABLE=1` mode: p50 / p90 of wall and CPU time per decision, ms. Any other
/// value than `1` is a comma-separated list of the networks to keep (`CAMRL_BENCH_TABLE=cam_rl,cam_rl_naive`).
/// `CAMRL_BENCH_HUMANS=10` restricts it to one crowd size.
fn table(filter: &str) {
    tch::set_num_threads(1);
    let sizes: Vec<usize> = match std::env::var("CAMRL_BENCH_HUMANS")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        Some(n) => vec![n],
        None => HUMANS.to_vec(),
    };
    let robot = robot();
    println!("| net | humans | wall p50 ms | wall p90 ms | cpu p50 ms | cpu p90 ms |");
    println!("|---|---|---|---|---|---|");
    tch::manual_seed(0);
    let vs = VarStore::new(Device::Cpu);
    for (label, net) in table_nets(&vs) {
        if filter != "1" && !filter.split(',').any(|f| f == label) {
            continue;
        }
        for n in sizes.iter().copied() {
            let humans = crowd(n);
            let obs = Observation {
                robot: &robot,
                humans: &humans,
                time: 0.0,
                time_step: 0.25,
                next_humans: None,
                human_ids: None,
            };
            let mut engine = Lookahead::new(&LookaheadConfig::default()).expect("default config");
            for _ in 0..100 {
                black_box(engine.evaluate(net.as_ref(), &obs).expect("decision"));
            }
            let (mut wall, mut cpu) = (Vec::new(), Vec::new());
            for _ in 0..2000 {
                let (t0, c0) = (std::time::Instant::now(), thread_cpu_ns());
                black_box(engine.evaluate(net.as_ref(), &obs).expect("decision"));
                cpu.push((thread_cpu_ns() - c0) as f64 * 1e-6);
                wall.push(t0.elapsed().as_secs_f64() * 1e3);
            }
            wall.sort_by(f64::total_cmp);
            cpu.sort_by(f64::total_cmp);
            println!(
                "| {label} | {n} | {:.3} | {:.3} | {:.3} | {:.3} |",
                percentile(&wall, 0.5),
                percentile(&wall, 0.9),
                percentile(&cpu, 0.5),
                percentile(&cpu, 0.9)
            );
        }
    }
}

/// `CAMRL_BENCH_FORWARD=<B>`: p50 CPU time of the network forward alone (no grad) on `B`
/// states with 10 humans; `B = 1` shows the fixed per-op cost of a network.
fn forward_table(b: usize) {
    tch::set_num_threads(1);
    let robot = robot();
    let humans = crowd(10);
    let distinct = std::env::var_os("CAMRL_BENCH_DISTINCT").is_some();
    let mut builder = BatchBuilder::new();
    builder.begin(humans.len());
    for i in 0..b {
        let mut r = robot;
        if distinct {
            let a = i as f64 * 0.39;
            r.velocity = Vec2::new(a.cos(), a.sin()) * (0.1 + (i % 5) as f64 * 0.2);
            r.position += r.velocity * 0.25;
        }
        builder.push(&r, &humans).expect("finite");
    }
    let batch = builder.to_batch();
    tch::manual_seed(0);
    let vs = VarStore::new(Device::Cpu);
    let only = std::env::var("CAMRL_BENCH_NET").unwrap_or_default();
    for (label, net) in table_nets(&vs) {
        if !only.is_empty() && label != only {
            continue;
        }
        let mut cpu = Vec::new();
        for i in 0..2100 {
            let c0 = thread_cpu_ns();
            let _ = tch::no_grad(|| black_box(net.forward(&batch)));
            if i >= 100 {
                cpu.push((thread_cpu_ns() - c0) as f64 * 1e-6);
            }
        }
        cpu.sort_by(f64::total_cmp);
        println!(
            "| {label} | B = {b} | forward cpu p50 {:.3} ms |",
            percentile(&cpu, 0.5)
        );
    }
}

criterion_group!(benches, decision, parts);

fn main() {
    if let Some(b) = std::env::var("CAMRL_BENCH_FORWARD")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        forward_table(b);
        return;
    }
    if let Ok(filter) = std::env::var("CAMRL_BENCH_TABLE") {
        table(&filter);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
