//! `camrl bench`: the performance anchors of DESIGN §9 as one table (criterion benches in
//! `benches/` go deeper), each figure next to a yardstick measured in the same run, so that a
//! table taken on a slow or loaded machine cannot pass for a fast one.
//!
//! 0. the machine: CPU model and its SIMD flags (avx2, fma, avx512f, amx), logical CPUs, and a
//!    one-thread f32 sgemm yardstick (512³ `mm`, best of several); the load average at the
//!    start and at the end, with a WARNING when the 1-minute load exceeds 0.5 per CPU;
//! 1. simulator: steps per second on one core, paper preset, circle crossing, ORCA robot,
//!    episodes regenerated from test seeds as they end (a realistic mix of states);
//! 2. decision latency: one lookahead over all 81 actions, one libtorch thread, p50/p99, next
//!    to (a) the matrix products of one decision alone (the network's GEMM shapes at that
//!    batch, into persistent outputs, as the fused path does them) and (b) the plain tch
//!    forward (`ValueNet::forward_unfused`, no_grad) of the decision's 81 next states; and
//!    the decision as shipped (`--model`'s weights and recorded lookahead: collision horizon,
//!    speeding-up check) 2 s into a crossing, next to the same weights without the horizon;
//! 3. one SGD step (batch 100, 10 humans), forward + backward + update, p50: tch autograd and,
//!    where the network has one (CAM-RL, SARL), the fused step (`ValueNet::mse_backward`),
//!    measured alternately in the same run so that both see the same machine load;
//! 4. training throughput: a short real training run (imitation + RL episodes with their 100
//!    batches) and the full paper schedule projected from it.
//!
//! `--json FILE` writes the same rows as data, with the machine and the load.

use anyhow::{Context, Result};
use camrl::policy::nets::{NetConfig, NetKind, HUMAN_DIM, ROBOT_DIM};
use camrl::policy::{JointState, LookaheadConfig, LookaheadPolicy, ValueModel};
use camrl::sim::{
    case_seed, scenario, Observation, OrcaRobot, Phase, RobotPolicy, ScenarioKind, SimConfig,
    Simulator,
};
use camrl::train::{train, Optimizer, OptimizerKind, RunOptions, TrainConfig};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;
use std::time::{Duration, Instant};
use tch::{Kind, Tensor};

/// Arguments of `camrl bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Seconds to measure each configuration.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Human counts of the simulator benchmark.
    #[arg(long, value_delimiter = ',', default_value = "5,10")]
    sim_humans: Vec<usize>,
    /// Human counts of the decision benchmark.
    #[arg(long, value_delimiter = ',', default_value = "1,5,10,20,50")]
    decision_humans: Vec<usize>,
    /// Networks to measure.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "cam_rl,sarl,lstm_rl,cadrl"
    )]
    nets: Vec<String>,
    /// Skip the training-throughput run (it takes about a minute).
    #[arg(long)]
    no_train: bool,
    /// Also write the table as JSON (machine, load, one object per row) to this file.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// The shipped CAM-RL file: its weights and recorded lookahead give the "as shipped"
    /// decision rows (a warning and no such rows when it cannot be loaded).
    #[arg(long, value_name = "FILE", default_value = "models/cam_rl.safetensors")]
    model: PathBuf,
}

/// Runs `camrl bench`.
pub fn run(a: BenchArgs) -> Result<()> {
    tch::set_num_threads(1);
    let budget = Duration::from_secs_f64(a.seconds);
    let load_start = LoadAvg::read();
    let machine = Machine::measure();
    println!("{}", machine.line());
    print_load_average("start", &load_start, machine.logical_cpus);
    let mut table = Table::default();
    table.header();
    for &n in &a.sim_humans {
        let rate = sim_steps_per_second(n, budget)?;
        table.push(Row::new(
            "sim step, paper preset, ORCA robot, one core",
            format!("{n} humans"),
            "steps/s",
            vec![("rate".into(), rate), ("per step [µs]".into(), 1e6 / rate)],
        ));
    }
    let kinds: Vec<NetKind> = a
        .nets
        .iter()
        .map(|s| serde_json::from_value(serde_json::Value::String(s.clone())))
        .collect::<Result<_, _>>()?;
    for &kind in &kinds {
        let cfg = NetConfig::default_for(kind);
        let model = ValueModel::new(&cfg, 0)?;
        let mut policy = LookaheadPolicy::new(Box::new(model), &LookaheadConfig::default())?;
        let mut shipped = match kind {
            NetKind::CamRl => shipped_pair(&a.model),
            _ => None,
        };
        for &n in &a.decision_humans {
            let d = decision_latency(&mut policy, n, budget)?;
            let gemms = gemm_plan(&cfg, n as i64, d.states as i64);
            let (gemm_ms, gflop) = time_gemms(&gemms, budget / 2)?;
            let name = format!("decision, {kind:?}, {} actions, one thread", d.states);
            let values = vec![("p50".into(), d.p50), ("p99".into(), d.p99)];
            let mut row = Row::new(&name, format!("{n} humans"), "ms", values.clone());
            row.yardstick = Some(Yardstick {
                name: format!(
                    "its {} GEMMs alone ({:.1} MFLOP, {:.0} GFLOP/s)",
                    gemms.len(),
                    gflop * 1e3,
                    gflop / (gemm_ms * 1e-3)
                ),
                value: gemm_ms,
                unit: "ms".into(),
            });
            table.push(row.with_ratio());
            let mut row = Row::new(&name, format!("{n} humans"), "ms", values);
            row.yardstick = Some(Yardstick {
                name: format!("plain tch forward of its {} states, no_grad", d.states),
                value: d.unfused_p50,
                unit: "ms".into(),
            });
            table.push(row.with_ratio());
            if let Some((shipped, bare)) = shipped.as_mut() {
                // What the node runs with the shipped file, mid-crossing: its whole recorded
                // lookahead (collision horizon over straight, ORCA-rolled-out and, for humans
                // still speeding up, speeding-up paths) against the same weights without it.
                let (s, b) = shipped_latency(shipped, bare, n, budget)?;
                let name = format!(
                    "decision as shipped ({}), {} actions, one thread, mid-crossing{}",
                    a.model.display(),
                    s.states,
                    if s.speeding {
                        ", speeding-up paths checked"
                    } else {
                        ""
                    }
                );
                let mut row = Row::new(
                    &name,
                    format!("{n} humans"),
                    "ms",
                    vec![("p50".into(), s.p50), ("p99".into(), s.p99)],
                );
                row.yardstick = Some(Yardstick {
                    name: "the same weights and state without the collision horizon".into(),
                    value: b.p50,
                    unit: "ms".into(),
                });
                table.push(row.with_ratio());
            }
        }
    }
    for &kind in &kinds {
        let name = format!("SGD step, {kind:?}, batch 100, one thread");
        match sgd_step_ms(kind, budget)? {
            (p50, None) => table.push(Row::new(
                &name,
                "10 humans".into(),
                "ms",
                vec![("autograd p50".into(), p50)],
            )),
            (p50, Some(fused)) => {
                let mut row = Row::new(
                    &name,
                    "10 humans".into(),
                    "ms",
                    vec![("fused p50".into(), fused)],
                );
                row.yardstick = Some(Yardstick {
                    name: "autograd p50, alternating with it".into(),
                    value: p50,
                    unit: "ms".into(),
                });
                table.push(row.with_ratio());
            }
        }
    }
    if !a.no_train {
        let (il_s, rl_ep_s, il_epoch_s) = training_throughput()?;
        let full = 3000.0 * il_s + 50.0 * il_epoch_s * 3000.0 / 200.0 + 10_000.0 * rl_ep_s;
        let rows = [
            (
                "training, CAM-RL, 10 humans: demonstrations",
                "200 episodes",
                "s",
                vec![("time".into(), il_s * 200.0)],
            ),
            (
                "training, CAM-RL, 10 humans: one imitation epoch",
                "200 demos",
                "s",
                vec![("time".into(), il_epoch_s)],
            ),
            (
                "training, CAM-RL, 10 humans: RL episode incl. 100 batches",
                "",
                "s",
                vec![
                    ("time".into(), rl_ep_s),
                    ("rate [episodes/min]".into(), 60.0 / rl_ep_s),
                ],
            ),
            (
                "projected full schedule (3k IL × 50 epochs + 10k RL)",
                "",
                "h",
                vec![("time".into(), full / 3600.0)],
            ),
        ];
        for (name, size, unit, values) in rows {
            table.push(Row::new(name, size.into(), unit, values));
        }
    }
    let load_end = LoadAvg::read();
    print_load_average("end", &load_end, machine.logical_cpus);
    if let Some(path) = &a.json {
        let loaded = [&load_start, &load_end]
            .iter()
            .any(|l| l.as_ref().is_some_and(|l| l.loaded(machine.logical_cpus)));
        let doc = serde_json::json!({
            "machine": machine,
            "load": {
                "start": load_start,
                "end": load_end,
                "threshold_per_cpu": LOAD_PER_CPU,
                "loaded": loaded,
            },
            "rows": table.rows,
        });
        std::fs::write(path, serde_json::to_string_pretty(&doc)? + "\n")
            .with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}

/// The 1-minute load per logical CPU above which figures count as taken under load.
const LOAD_PER_CPU: f64 = 0.5;

/// The machine the figures come from.
#[derive(Debug, Serialize)]
struct Machine {
    cpu_model: String,
    /// Logical CPUs listed in /proc/cpuinfo (0: unknown).
    logical_cpus: usize,
    /// CPUs this process may use (cgroups, affinity).
    available_parallelism: usize,
    /// Which of the SIMD flags that matter here the CPU has.
    flags: Vec<String>,
    /// One-thread f32 sgemm, 512 × 512 × 512 `mm`, best of several.
    sgemm_512_gflops: f64,
    libtorch_threads: i32,
}

/// The flags of /proc/cpuinfo that matter for these kernels (MKL's and ours).
const FLAGS: [&str; 7] = [
    "avx2",
    "fma",
    "avx512f",
    "avx512_bf16",
    "amx_tile",
    "amx_bf16",
    "amx_int8",
];

/// (model name, number of `processor` entries, the [`FLAGS`] present) of /proc/cpuinfo text.
fn parse_cpuinfo(text: &str) -> (String, usize, Vec<String>) {
    let field = |line: &str, key: &str| {
        let (k, v) = line.split_once(':')?;
        (k.trim() == key).then(|| v.trim().to_string())
    };
    let mut model = String::new();
    let mut count = 0;
    let mut flags: Vec<String> = Vec::new();
    for line in text.lines() {
        if field(line, "processor").is_some() {
            count += 1;
        } else if let Some(m) = field(line, "model name").filter(|_| model.is_empty()) {
            model = m;
        } else if let Some(f) = field(line, "flags").filter(|_| flags.is_empty()) {
            let have: Vec<&str> = f.split_whitespace().collect();
            flags = FLAGS
                .iter()
                .filter(|x| have.contains(x))
                .map(|x| x.to_string())
                .collect();
        }
    }
    (model, count, flags)
}

impl Machine {
    fn measure() -> Machine {
        let text = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
        let (cpu_model, logical_cpus, flags) = parse_cpuinfo(&text);
        Machine {
            cpu_model: if cpu_model.is_empty() {
                "unknown".into()
            } else {
                cpu_model
            },
            logical_cpus,
            available_parallelism: std::thread::available_parallelism().map_or(0, |n| n.get()),
            flags,
            sgemm_512_gflops: sgemm_gflops(512, 10),
            libtorch_threads: tch::get_num_threads(),
        }
    }

    fn line(&self) -> String {
        let flags = if self.flags.is_empty() {
            "none of avx2/avx512f/amx".to_string()
        } else {
            self.flags.join(" ")
        };
        format!(
            "machine: {} | {} logical CPUs ({} available) | {flags} | sgemm 512³, {} thread: {:.1} GFLOP/s (best of 10)",
            self.cpu_model,
            self.logical_cpus,
            self.available_parallelism,
            self.libtorch_threads,
            self.sgemm_512_gflops
        )
    }
}

/// GFLOP/s of the best of `tries` f32 `mm`s of `n × n` by `n × n` (into a persistent output),
/// on the current libtorch threads.
fn sgemm_gflops(n: i64, tries: usize) -> f64 {
    let opts = (Kind::Float, tch::Device::Cpu);
    let (a, b, out) = (
        Tensor::randn([n, n], opts),
        Tensor::randn([n, n], opts),
        Tensor::zeros([n, n], opts),
    );
    let _ = a.mm_out(&out, &b);
    let best = (0..tries)
        .map(|_| {
            let t = Instant::now();
            let _ = a.mm_out(&out, &b);
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min);
    2.0 * (n * n * n) as f64 / best / 1e9
}

/// Prints the load average at `when`, with a warning when figures taken now would be
/// taken under load.
pub(crate) fn print_load_average(when: &str, load: &Option<LoadAvg>, cpus: usize) {
    match load {
        Some(l) => {
            println!(
                "load average at {when}: {:.2} {:.2} {:.2} ({cpus} CPUs)",
                l.one, l.five, l.fifteen
            );
            if l.loaded(cpus) {
                println!(
                    "WARNING: 1-minute load {:.2} at {when} exceeds 0.5 per CPU ({cpus} CPUs): \
                     figures taken under load are not comparable",
                    l.one
                );
            }
        }
        None => println!("load average at {when}: unknown (no /proc/loadavg)"),
    }
}

/// The number of `processor` entries of /proc/cpuinfo (0: unknown).
pub(crate) fn logical_cpus() -> usize {
    std::fs::read_to_string("/proc/cpuinfo")
        .map(|t| parse_cpuinfo(&t).1)
        .unwrap_or(0)
}

/// The load average of /proc/loadavg.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub(crate) struct LoadAvg {
    one: f64,
    five: f64,
    fifteen: f64,
}

/// The three load averages of /proc/loadavg text ("0.52 0.58 0.59 1/467 12345").
fn parse_loadavg(text: &str) -> Option<LoadAvg> {
    let mut it = text.split_whitespace().map(str::parse::<f64>);
    Some(LoadAvg {
        one: it.next()?.ok()?,
        five: it.next()?.ok()?,
        fifteen: it.next()?.ok()?,
    })
}

impl LoadAvg {
    pub(crate) fn read() -> Option<LoadAvg> {
        parse_loadavg(&std::fs::read_to_string("/proc/loadavg").ok()?)
    }

    /// Whether the 1-minute load exceeds [`LOAD_PER_CPU`] per CPU (unknown CPU count: 1).
    fn loaded(&self, cpus: usize) -> bool {
        self.one > LOAD_PER_CPU * cpus.max(1) as f64
    }
}

/// What a figure is compared with.
#[derive(Clone, Debug, Serialize)]
struct Yardstick {
    name: String,
    value: f64,
    unit: String,
}

/// One figure of a row.
#[derive(Clone, Debug, Serialize)]
struct Value {
    label: String,
    value: f64,
    unit: String,
}

/// One row of the table.
#[derive(Clone, Debug, Serialize)]
struct Row {
    name: String,
    size: String,
    /// The figures; the first is the one compared with the yardstick.
    values: Vec<Value>,
    /// The first figure's unit.
    unit: String,
    yardstick: Option<Yardstick>,
    /// The first value over the yardstick's.
    ratio: Option<f64>,
}

impl Row {
    /// A row of `values` (label, value), in `unit` unless a label gives its own as
    /// "label [unit]".
    fn new(name: &str, size: String, unit: &str, values: Vec<(String, f64)>) -> Row {
        let values = values
            .into_iter()
            .map(|(label, value)| match label.split_once(" [") {
                Some((l, u)) => Value {
                    label: l.into(),
                    value,
                    unit: u.trim_end_matches(']').into(),
                },
                None => Value {
                    label,
                    value,
                    unit: unit.into(),
                },
            })
            .collect::<Vec<_>>();
        Row {
            name: name.into(),
            size,
            unit: values.first().map_or(unit.into(), |v| v.unit.clone()),
            values,
            yardstick: None,
            ratio: None,
        }
    }

    fn with_ratio(mut self) -> Row {
        self.ratio = match (&self.yardstick, self.values.first()) {
            (Some(y), Some(v)) if y.value > 0.0 => Some(v.value / y.value),
            _ => None,
        };
        self
    }

    /// The row as a markdown table line.
    fn markdown(&self) -> String {
        let digits = |v: f64| match v.abs() {
            x if x >= 100.0 => format!("{v:.0}"),
            x if x >= 10.0 => format!("{v:.1}"),
            x if x >= 1.0 => format!("{v:.2}"),
            _ => format!("{v:.3}"),
        };
        let result = self
            .values
            .iter()
            .map(|v| format!("{} {} {}", v.label, digits(v.value), v.unit))
            .collect::<Vec<_>>()
            .join(", ");
        let yardstick = self.yardstick.as_ref().map_or(String::new(), |y| {
            format!("{}: {} {}", y.name, digits(y.value), y.unit)
        });
        let ratio = self.ratio.map_or(String::new(), |r| format!("{r:.2}"));
        format!(
            "| {} | {} | {result} | {yardstick} | {ratio} |",
            self.name, self.size
        )
    }
}

/// The rows, printed as they come.
#[derive(Default)]
struct Table {
    rows: Vec<Row>,
}

impl Table {
    fn header(&self) {
        println!("| what | size | result | yardstick (same run) | ratio |");
        println!("|---|---|---|---|---|");
    }

    fn push(&mut self, row: Row) {
        println!("{}", row.markdown());
        self.rows.push(row);
    }
}

/// One matrix product: `batch` × ([m, k] by [k, n]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Gemm {
    batch: i64,
    m: i64,
    k: i64,
    n: i64,
}

const fn gemm(batch: i64, m: i64, k: i64, n: i64) -> Gemm {
    Gemm { batch, m, k, n }
}

impl Gemm {
    fn flop(&self) -> f64 {
        2.0 * (self.batch * self.m * self.k * self.n) as f64
    }
}

/// `rows` × (the layers of an MLP `dims[0] → dims[1] → …`).
fn mlp_gemms(rows: i64, dims: &[i64]) -> Vec<Gemm> {
    dims.windows(2).map(|w| gemm(1, rows, w[0], w[1])).collect()
}

/// The matrix products that one forward of `cfg` does on `states` states with `humans` humans
/// each (the shapes its inference path uses: for CAM-RL those of `cam_rl/fused.rs` and
/// `gru/fused.rs`, for the baselines those of their tch forward).
fn gemm_plan(cfg: &NetConfig, humans: i64, states: i64) -> Vec<Gemm> {
    let (b, n, m) = (states, humans, states * humans);
    let pair = ROBOT_DIM + HUMAN_DIM;
    let dims = |input: i64, hidden: &[i64], output: Option<i64>| {
        let mut d = vec![input];
        d.extend_from_slice(hidden);
        d.extend(output);
        d
    };
    let mut out = Vec::new();
    match cfg {
        NetConfig::CamRl(c) => {
            let h = c.hidden;
            // Robot cell from a zero state: one product.
            out.push(gemm(1, b, ROBOT_DIM, 6 * h));
            if n > 0 {
                // Bi-GRU: input projections of both directions (a row of ones carries b_ih),
                // then W_hh h per step after the first, both directions in one `bmm`.
                out.push(gemm(2, 3 * h, HUMAN_DIM + 1, m));
                out.extend((1..n).map(|_| gemm(2, 3 * h, h, b)));
                // ψ_hr feature-major: [out, in (+1)] × [in, N·B].
                let psi = dims(2 * h, &c.interaction_dims, Some(2 * h));
                out.extend(psi.windows(2).enumerate().map(|(i, w)| {
                    let k = if i == 0 { w[0] + 1 } else { w[0] };
                    gemm(1, w[1], k, m)
                }));
                if c.attention == camrl::policy::nets::cam_rl::AttentionKind::Scalar {
                    let score = dims(2 * h, &c.score_dims, Some(1));
                    out.extend(score.windows(2).map(|w| gemm(1, w[1], w[0] + 1, m)));
                }
            }
            out.extend(mlp_gemms(b, &dims(4 * h, &c.value_dims, Some(1))));
        }
        NetConfig::Sarl(c) => {
            if n > 0 {
                let e = *c.mlp1_dims.last().unwrap_or(&pair);
                out.extend(mlp_gemms(m, &dims(pair, &c.mlp1_dims, None)));
                out.extend(mlp_gemms(m, &dims(e, &c.mlp2_dims, None)));
                let att_in = if c.with_global_state { 2 * e } else { e };
                out.extend(mlp_gemms(m, &dims(att_in, &c.attention_hidden, Some(1))));
            }
            let crowd = *c
                .mlp2_dims
                .last()
                .unwrap_or(c.mlp1_dims.last().unwrap_or(&pair));
            out.extend(mlp_gemms(
                b,
                &dims(ROBOT_DIM + crowd, &c.value_hidden, Some(1)),
            ));
        }
        NetConfig::LstmRl(c) => {
            let h = c.hidden;
            if n > 0 {
                out.push(gemm(1, m, pair, 4 * h));
                out.extend((0..n).map(|_| gemm(1, b, h, 4 * h)));
            }
            out.extend(mlp_gemms(b, &dims(ROBOT_DIM + h, &c.value_hidden, Some(1))));
        }
        NetConfig::Cadrl(c) => {
            let layers = dims(pair, &c.value_hidden, Some(1));
            // The value of [δr ; 0] (the human-less value), then every pair.
            out.extend(mlp_gemms(b, &layers));
            if n > 0 {
                out.extend(mlp_gemms(m, &layers));
            }
        }
    }
    out
}

/// p50 (ms) of running every product of `plan` once, on random operands into persistent
/// outputs, and its GFLOP.
fn time_gemms(plan: &[Gemm], budget: Duration) -> Result<(f64, f64)> {
    let opts = (Kind::Float, tch::Device::Cpu);
    let ops: Vec<[Tensor; 3]> = plan
        .iter()
        .map(|g| {
            let shape = |a: i64, b: i64| {
                if g.batch == 1 {
                    vec![a, b]
                } else {
                    vec![g.batch, a, b]
                }
            };
            [
                Tensor::randn(shape(g.m, g.k), opts),
                Tensor::randn(shape(g.k, g.n), opts),
                Tensor::zeros(shape(g.m, g.n), opts),
            ]
        })
        .collect();
    let run = || -> Result<()> {
        for [a, b, out] in &ops {
            if a.dim() == 2 {
                let _ = a.f_mm_out(out, b)?;
            } else {
                let _ = a.f_bmm_out(out, b)?;
            }
        }
        Ok(())
    };
    for _ in 0..5 {
        run()?;
    }
    let mut samples = Vec::new();
    let start = Instant::now();
    while start.elapsed() < budget || samples.len() < 20 {
        let t = Instant::now();
        run()?;
        samples.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let gflop = plan.iter().map(Gemm::flop).sum::<f64>() / 1e9;
    Ok((percentile(&mut samples, 0.5), gflop))
}

/// Steps per second of the simulator with `n` humans and the ORCA robot deciding each step.
fn sim_steps_per_second(n: usize, budget: Duration) -> Result<f64> {
    let cfg = SimConfig::default();
    let mut sim = Simulator::new();
    let mut robot = OrcaRobot::new(cfg.orca);
    let mut case = 0;
    let mut world = scenario::generate(ScenarioKind::Circle, &cfg, n, case_seed(Phase::Test, case));
    let mut humans = Vec::with_capacity(n);
    let mut steps: u64 = 0;
    let start = Instant::now();
    while start.elapsed() < budget {
        for _ in 0..256 {
            humans.clear();
            humans.extend(world.humans.iter().map(|h| h.state.observable()));
            let obs = Observation {
                robot: &world.robot,
                humans: &humans,
                time: world.time,
                time_step: cfg.time_step,
                next_humans: None,
                human_ids: None,
            };
            let action = robot.act(&obs)?;
            let r = sim.step(&mut world, &cfg, action)?;
            steps += 1;
            if r.event.outcome().is_some() {
                case += 1;
                world = scenario::generate(
                    ScenarioKind::Circle,
                    &cfg,
                    n,
                    case_seed(Phase::Test, case % 500),
                );
            }
        }
    }
    Ok(steps as f64 / start.elapsed().as_secs_f64())
}

/// One decision's timing.
struct DecisionTiming {
    /// Next states the network evaluates (the actions).
    states: usize,
    p50: f64,
    p99: f64,
    /// p50 of the plain tch forward of those states under no_grad.
    unfused_p50: f64,
}

/// p50 and p99 of one decision with `n` humans of a paper-preset world, ms, and the plain
/// tch forward of its next states (alternating with the decisions).
/// The shipped file's policy (its recorded lookahead) and the same weights with the collision
/// horizon and the start escape off; `None`, with a warning, when the file does not load.
fn shipped_pair(path: &std::path::Path) -> Option<(LookaheadPolicy, LookaheadPolicy)> {
    let load = || -> Result<(LookaheadPolicy, LookaheadPolicy)> {
        let model = camrl::policy::PolicyModel::load(path)?;
        let shipped = model.policy()?;
        let mut bare = model.policy()?;
        bare.set_collision_horizon(0.0)?;
        bare.set_start_escape(0.0)?;
        Ok((shipped, bare))
    };
    match load() {
        Ok(pair) => Some(pair),
        Err(e) => {
            log::warn!("no \"decision as shipped\" rows: {}: {e:#}", path.display());
            None
        }
    }
}

/// Timing of a shipped decision mid-crossing.
struct ShippedTiming {
    states: usize,
    p50: f64,
    p99: f64,
    /// The speeding-up paths were checked (a human's speed rose since the decision before).
    speeding: bool,
}

/// One decision 2 s into test case 0 with `n` humans walking (the robot at its start,
/// invisible), after the decision one step earlier (untimed, so that the humans' speeding-up
/// is seen as the node sees it): the state the node decides on mid-crossing, not the first
/// decision, where every human stands. `shipped` and `bare` alternate, so both see the same
/// machine load.
fn shipped_latency(
    shipped: &mut LookaheadPolicy,
    bare: &mut LookaheadPolicy,
    n: usize,
    budget: Duration,
) -> Result<(ShippedTiming, ShippedTiming)> {
    let cfg = SimConfig::default();
    let mut world = scenario::generate(ScenarioKind::Circle, &cfg, n, case_seed(Phase::Test, 0));
    let mut sim = Simulator::new();
    let mut before = Vec::new();
    for _ in 0..8 {
        before = world.observed_humans();
        sim.step(&mut world, &cfg, camrl::geometry::vec2(0.0, 0.0))?;
    }
    let now = world.observed_humans();
    let obs = |humans, time| Observation {
        robot: &world.robot,
        humans,
        time,
        time_step: cfg.time_step,
        next_humans: None,
        human_ids: None,
    };
    let (earlier, later) = (
        obs(&before, world.time - cfg.time_step),
        obs(&now, world.time),
    );
    let mut samples = [Vec::new(), Vec::new()];
    let mut speeding = [false; 2];
    let start = Instant::now();
    while start.elapsed() < budget || samples[0].len() < 20 {
        for (k, policy) in [&mut *shipped, &mut *bare].into_iter().enumerate() {
            policy.reset();
            policy.act(&earlier)?;
            let t = Instant::now();
            policy.act(&later)?;
            samples[k].push(t.elapsed().as_secs_f64() * 1e3);
            speeding[k] = policy.lookahead().speeding_checked();
        }
    }
    let [mut s, mut b] = samples;
    let timing = |samples: &mut Vec<f64>, policy: &LookaheadPolicy, speeding| ShippedTiming {
        states: policy.lookahead().len(),
        p50: percentile(samples, 0.5),
        p99: percentile(samples, 0.99),
        speeding,
    };
    Ok((
        timing(&mut s, shipped, speeding[0]),
        timing(&mut b, bare, speeding[1]),
    ))
}

fn decision_latency(
    policy: &mut LookaheadPolicy,
    n: usize,
    budget: Duration,
) -> Result<DecisionTiming> {
    let cfg = SimConfig::default();
    let world = scenario::generate(ScenarioKind::Circle, &cfg, n, case_seed(Phase::Test, 0));
    let humans: Vec<_> = world.humans.iter().map(|h| h.state.observable()).collect();
    let obs = Observation {
        robot: &world.robot,
        humans: &humans,
        time: 0.0,
        time_step: cfg.time_step,
        next_humans: None,
        human_ids: None,
    };
    for _ in 0..5 {
        policy.act(&obs)?;
    }
    let look = policy.lookahead();
    let states: Vec<JointState> = (0..look.len()).map_while(|i| look.next_state(i)).collect();
    let batch = JointState::to_batch(&states);
    let net = policy.net().clone();
    let (mut samples, mut unfused) = (Vec::new(), Vec::new());
    let start = Instant::now();
    while start.elapsed() < budget || samples.len() < 20 {
        let t = Instant::now();
        policy.act(&obs)?;
        samples.push(t.elapsed().as_secs_f64() * 1e3);
        let guard = net.lock();
        let t = Instant::now();
        let _ = tch::no_grad(|| guard.forward_unfused(&batch));
        unfused.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok(DecisionTiming {
        states: states.len(),
        p50: percentile(&mut samples, 0.5),
        p99: percentile(&mut samples, 0.99),
        unfused_p50: percentile(&mut unfused, 0.5),
    })
}

/// p50 of one SGD step (forward, MSE, backward, momentum update) at batch 100 × 10 humans, ms,
/// with tch autograd and (where the network has one) with its fused step, alternating.
fn sgd_step_ms(kind: NetKind, budget: Duration) -> Result<(f64, Option<f64>)> {
    let cfg = SimConfig::default();
    let model = ValueModel::new(&NetConfig::default_for(kind), 0)?;
    let mut opt = Optimizer::new(model.var_store(), OptimizerKind::Sgd, 1e-3, 0.9);
    let fused_model = ValueModel::new(&NetConfig::default_for(kind), 0)?;
    let mut fused_opt = Optimizer::new(fused_model.var_store(), OptimizerKind::Sgd, 1e-3, 0.9);
    let states: Vec<JointState> = (0..100)
        .map(|i| {
            let w = scenario::generate(ScenarioKind::Circle, &cfg, 10, case_seed(Phase::Train, i));
            let h: Vec<_> = w.humans.iter().map(|h| h.state.observable()).collect();
            JointState::new(&w.robot, &h)
        })
        .collect::<Result<_, _>>()?;
    let batch = JointState::to_batch(&states);
    let target = Tensor::zeros([100], (Kind::Float, tch::Device::Cpu));
    let has_fused = fused_model.net().mse_backward(&batch, &target).is_some();
    let (mut samples, mut fused) = (Vec::new(), Vec::new());
    let start = Instant::now();
    while start.elapsed() < budget || samples.len() < 20 {
        let t = Instant::now();
        opt.zero_grad();
        let loss = (model.net().forward(&batch) - &target)
            .square()
            .mean(Kind::Float);
        loss.backward();
        opt.step();
        samples.push(t.elapsed().as_secs_f64() * 1e3);
        if has_fused {
            let t = Instant::now();
            fused_opt.zero_grad();
            if let Some(step) = fused_model.net().mse_backward(&batch, &target) {
                step?;
            }
            fused_opt.step();
            fused.push(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let fused = has_fused.then(|| percentile(&mut fused, 0.5));
    Ok((percentile(&mut samples, 0.5), fused))
}

/// A short real training run: (s per demonstration, s per RL episode, s per imitation epoch).
fn training_throughput() -> Result<(f64, f64, f64)> {
    let dir = std::env::temp_dir().join(format!("camrl-bench-{}", std::process::id()));
    let mut c = TrainConfig {
        name: "bench".into(),
        output_dir: dir.clone(),
        ..Default::default()
    };
    c.imitation.episodes = 200;
    c.imitation.epochs = 2;
    c.rl.episodes = 30;
    c.rl.validation_interval = 1_000_000;
    c.rl.validation_cases = 0;
    c.checkpoint_interval = 1_000_000;
    let opts = RunOptions {
        progress: false,
        stop_after: Some(0),
        ..Default::default()
    };
    let _ = train(&c, &opts)?;
    let rows = camrl::train::read_log(&dir.join("bench").join("log.csv"))?;
    let at = |e: usize| {
        rows.iter()
            .find(|r| r.phase == "il_epoch" && r.episode == e)
            .map(|r| r.elapsed_s)
    };
    let (e0, e1) = (at(0).unwrap_or(0.0), at(1).unwrap_or(0.0));
    let epoch_s = e1 - e0;
    let demos = (e0 - epoch_s).max(0.0) / 200.0;
    let t1 = Instant::now();
    let _ = train(
        &c,
        &RunOptions {
            progress: false,
            resume: true,
            ..Default::default()
        },
    )?;
    let rl_ep = t1.elapsed().as_secs_f64() / 30.0;
    let _ = std::fs::remove_dir_all(&dir);
    Ok((demos, rl_ep, epoch_s))
}

/// The `q` quantile of `samples` (nearest rank; sorts them).
pub(crate) fn percentile(samples: &mut [f64], q: f64) -> f64 {
    samples.sort_by(|a, b| a.total_cmp(b));
    let i = ((samples.len() as f64 - 1.0) * q).round() as usize;
    samples[i.min(samples.len().saturating_sub(1))]
}

#[cfg(test)]
mod tests {
    use super::*;

    const CPUINFO: &str = "processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Xeon(R) Platinum 8480C\nflags\t\t: fpu sse2 avx avx2 fma avx512f avx512bw amx_bf16 amx_tile\n\nprocessor\t: 1\nmodel name\t: Intel(R) Xeon(R) Platinum 8480C\nflags\t\t: fpu sse2 avx avx2 fma avx512f avx512bw amx_bf16 amx_tile\n\n";

    #[test]
    fn cpuinfo_gives_model_count_and_the_flags_that_matter() {
        let (model, count, flags) = parse_cpuinfo(CPUINFO);
        assert_eq!(model, "Intel(R) Xeon(R) Platinum 8480C");
        assert_eq!(count, 2);
        assert_eq!(flags, ["avx2", "fma", "avx512f", "amx_tile", "amx_bf16"]);
        // "avx512f" must not match "avx512fp16"-like prefixes, nor "avx2" match "avx".
        let (_, _, flags) = parse_cpuinfo("flags : avx avx512fp16\n");
        assert!(flags.is_empty(), "{flags:?}");
        assert_eq!(parse_cpuinfo(""), (String::new(), 0, vec![]));
    }

    #[test]
    fn loadavg_parses_and_flags_load_above_half_a_cpu() {
        let l = parse_loadavg("3.68 4.30 4.70 5/467 12345\n").unwrap();
        assert_eq!((l.one, l.five, l.fifteen), (3.68, 4.30, 4.70));
        assert!(l.loaded(2) && !l.loaded(8));
        assert!(!parse_loadavg("1.00 1.00 1.00 1/2 3").unwrap().loaded(2));
        assert!(parse_loadavg("").is_none());
        assert!(parse_loadavg("x 1 2").is_none());
    }

    #[test]
    fn gemm_plans_count_the_documented_flops() {
        // CAM-RL, 10 humans, 81 states: ≈ 83 MFLOP (docs/model.md: ψ_hr 49, GRU steps 22,
        // value head 9, input projections 4 — with its ones rows the fused path does a bit more).
        let plan = gemm_plan(&NetConfig::default_for(NetKind::CamRl), 10, 81);
        let mflop = plan.iter().map(Gemm::flop).sum::<f64>() / 1e6;
        assert!((80.0..90.0).contains(&mflop), "{mflop}");
        assert_eq!(plan.len(), 1 + 1 + 9 + 2 + 4);
        // SARL without humans is its value head only: 55 → 150 → 100 → 100 → 1.
        let plan = gemm_plan(&NetConfig::default_for(NetKind::Sarl), 0, 81);
        assert_eq!(
            plan,
            [
                gemm(1, 81, 55, 150),
                gemm(1, 81, 150, 100),
                gemm(1, 81, 100, 100),
                gemm(1, 81, 100, 1)
            ]
        );
    }

    #[test]
    fn rows_carry_their_ratio_and_print_every_column() {
        let mut row = Row::new("x", "1 human".into(), "ms", vec![("p50".into(), 2.0)]);
        row.yardstick = Some(Yardstick {
            name: "y".into(),
            value: 0.5,
            unit: "ms".into(),
        });
        let row = row.with_ratio();
        assert_eq!(row.ratio, Some(4.0));
        assert_eq!(
            row.markdown(),
            "| x | 1 human | p50 2.00 ms | y: 0.500 ms | 4.00 |"
        );
        let json = serde_json::to_value(&row).unwrap();
        assert_eq!(json["yardstick"]["value"], 0.5);
        assert_eq!(json["values"][0]["label"], "p50");
        let row = Row::new(
            "s",
            "".into(),
            "steps/s",
            vec![("rate".into(), 4.0), ("per step [µs]".into(), 0.25)],
        );
        assert_eq!(
            row.markdown(),
            "| s |  | rate 4.00 steps/s, per step 0.250 µs |  |  |"
        );
    }
}
