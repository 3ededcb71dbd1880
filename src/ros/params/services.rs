//! The six `rcl_interfaces` parameter services of a node, answered from its parameter table,
//! so that `ros2 param describe` shows each parameter's description, range and read-only flag
//! (ros2-client's own services answer "(description missing, not implemented)", no range,
//! never read-only), in both request/reply mappings a Jazzy peer may use.
//!
//! | service | answer |
//! |---|---|
//! | `~/list_parameters` | the table's names (prefixes and depth as rclcpp) |
//! | `~/get_parameters`, `~/get_parameter_types` | current values / type codes; unknown: `NOT_SET` |
//! | `~/describe_parameters` | [`descriptor`] of each row; any unknown name: an empty answer (rclcpp) |
//! | `~/set_parameters` | each parameter on its own: checked, then applied |
//! | `~/set_parameters_atomically` | all or none |
//!
//! How it works:
//! 1. [`ParamState`] holds the node's current [`ParamSet`] and its `apply` hook. A change
//!    is checked by [`ParamSet::with_update`] (name, type, range, static parameters refused)
//!    and then handed whole to `apply` (the node re-validates its configuration and takes
//!    it, or refuses with a reason); only then does it become current. Pure and tested
//!    without DDS.
//! 2. [`ParamServices::start`] creates the servers on the node twice — in the "Enhanced"
//!    mapping of rmw_fastrtps (Jazzy's default; the request id in the sample's related
//!    identity) and in the mapping of rmw_cyclonedds (the request id in the payload) — one
//!    task each, and publishes every accepted change on `/parameter_events`. The node must
//!    be created with `start_parameter_services(false)` so that ros2-client does not serve
//!    the same names.

use std::sync::{Arc, Mutex, PoisonError};

use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse,
    SetParametersRequest, SetParametersResponse,
};
use ros2_client::{Context, Message, Node, Publisher, ServiceMapping, ServiceTypeName};
use tokio::task::JoinHandle;

use super::{ParamKind, ParamSet, ParamSpec, ParamValue};
use crate::ros::participant::create_error;
use crate::ros::{create_server_in, qos, serve_requests, ParticipantError, TopicName};

/// What a node does with a changed parameter set: take it (`Ok`) or refuse it with a reason.
pub type ApplyParams = Box<dyn FnMut(&ParamSet) -> Result<(), String> + Send>;

/// The `rcl_interfaces/msg/ParameterType` code of `kind`.
pub fn type_code(kind: ParamKind) -> u8 {
    match kind {
        ParamKind::Bool => raw::ParameterType::BOOL,
        ParamKind::Int => raw::ParameterType::INTEGER,
        ParamKind::Double => raw::ParameterType::DOUBLE,
        ParamKind::String => raw::ParameterType::STRING,
        ParamKind::StringArray => raw::ParameterType::STRING_ARRAY,
    }
}

/// The descriptor `ros2 param describe` shows for `spec`: its description, its range as a
/// floating-point (doubles) or integer (ints) range with step 0, and read-only unless it may
/// change at run time. ROS ranges are closed: an open end (`(0, 10]`) is given as its bound
/// and stated in `additional_constraints`, as is an infinite end (left unbounded there).
pub fn descriptor(spec: &ParamSpec) -> raw::ParameterDescriptor {
    let mut constraints = Vec::new();
    let (mut floating_point_range, mut integer_range) = (Vec::new(), Vec::new());
    if let Some(r) = spec.range {
        constraints.push(format!("range {r}"));
        let (lo, hi) = (r.min, r.max);
        match spec.kind {
            ParamKind::Double => floating_point_range.push(raw::FloatingPointRange {
                from_value: if lo.is_finite() { lo } else { f64::MIN },
                to_value: if hi.is_finite() { hi } else { f64::MAX },
                step: 0.0,
            }),
            ParamKind::Int => integer_range.push(raw::IntegerRange {
                from_value: if lo.is_finite() {
                    lo.ceil() as i64
                } else {
                    i64::MIN
                },
                to_value: if hi.is_finite() {
                    hi.floor() as i64
                } else {
                    i64::MAX
                },
                step: 0,
            }),
            _ => {}
        }
    }
    if !spec.dynamic {
        constraints.push("set at start only (parameter file or -p)".into());
    }
    raw::ParameterDescriptor {
        name: spec.name.to_string(),
        r#type: type_code(spec.kind),
        description: spec.doc.to_string(),
        additional_constraints: constraints.join("; "),
        read_only: !spec.dynamic,
        dynamic_typing: false,
        floating_point_range,
        integer_range,
    }
}

fn raw_value(v: &ParamValue) -> raw::ParameterValue {
    raw::ParameterValue::from(ros2_client::ParameterValue::from(v))
}

fn not_set() -> raw::ParameterValue {
    raw::ParameterValue::from(ros2_client::ParameterValue::NotSet)
}

fn result(outcome: Result<(), String>) -> raw::SetParametersResult {
    match outcome {
        Ok(()) => raw::SetParametersResult {
            successful: true,
            reason: String::new(),
        },
        Err(reason) => raw::SetParametersResult {
            successful: false,
            reason,
        },
    }
}

/// A node's parameters as the services see them (module docs, step 1).
pub struct ParamState {
    params: ParamSet,
    apply: ApplyParams,
}

impl ParamState {
    /// The current set `params` and the node's `apply` hook.
    pub fn new(params: ParamSet, apply: ApplyParams) -> Self {
        ParamState { params, apply }
    }

    /// The current values.
    pub fn params(&self) -> &ParamSet {
        &self.params
    }

    /// `list_parameters`: names under `prefixes` (all when empty), at most `depth` levels of
    /// `.`-groups below them (0: any), and the groups of the names listed.
    pub fn list(&self, request: &ListParametersRequest) -> ListParametersResult {
        let depth = request.depth as usize;
        let within = |below: &str| depth == 0 || below.matches('.').count() < depth;
        let names: Vec<String> = self
            .params
            .specs()
            .iter()
            .map(|s| s.name)
            .filter(|name| {
                if request.prefixes.is_empty() {
                    return within(name);
                }
                request.prefixes.iter().any(|p| {
                    name == p
                        || name
                            .strip_prefix(p.as_str())
                            .and_then(|rest| rest.strip_prefix('.'))
                            .is_some_and(within)
                })
            })
            .map(str::to_string)
            .collect();
        let mut prefixes: Vec<String> = names
            .iter()
            .filter_map(|n| n.rsplit_once('.').map(|(group, _)| group.to_string()))
            .collect();
        prefixes.sort();
        prefixes.dedup();
        ListParametersResult { names, prefixes }
    }

    /// `get_parameters`: the value of each name, `NOT_SET` for an unknown one.
    pub fn get(&self, names: &[String]) -> Vec<raw::ParameterValue> {
        names
            .iter()
            .map(|n| self.params.get(n).map_or_else(not_set, raw_value))
            .collect()
    }

    /// `get_parameter_types`: the type code of each name, `NOT_SET` (0) for an unknown one.
    pub fn types(&self, names: &[String]) -> Vec<u8> {
        names
            .iter()
            .map(|n| {
                self.params
                    .spec(n)
                    .map_or(raw::ParameterType::NOT_SET, |s| type_code(s.kind))
            })
            .collect()
    }

    /// `describe_parameters`: the descriptor of each name; empty when one is unknown (as
    /// rclcpp, which refuses the whole request for an undeclared name).
    pub fn describe(&self, names: &[String]) -> Vec<raw::ParameterDescriptor> {
        names
            .iter()
            .map(|n| self.params.spec(n).map(descriptor))
            .collect::<Option<Vec<_>>>()
            .unwrap_or_default()
    }

    /// The set with every one of `params` changed, or why not.
    fn candidate(&self, params: &[raw::Parameter]) -> Result<ParamSet, String> {
        let mut next = self.params.clone();
        for p in params {
            let value = ros2_client::ParameterValue::from(p.value.clone());
            let value = ParamValue::try_from(&value).map_err(|e| e.to_string())?;
            next = next
                .with_update(&p.name, value)
                .map_err(|e| e.to_string())?;
        }
        Ok(next)
    }

    /// Makes `params` current if the candidate passes and the node takes it.
    fn change(&mut self, params: &[raw::Parameter]) -> Result<(), String> {
        let next = self.candidate(params)?;
        (self.apply)(&next)?;
        self.params = next;
        Ok(())
    }

    /// `set_parameters`: each parameter on its own; the results, and the parameters that
    /// changed (for `/parameter_events`).
    pub fn set(
        &mut self,
        params: &[raw::Parameter],
    ) -> (Vec<raw::SetParametersResult>, Vec<raw::Parameter>) {
        let mut changed = Vec::new();
        let results = params
            .iter()
            .map(|p| {
                let outcome = self.change(std::slice::from_ref(p));
                if outcome.is_ok() {
                    changed.push(p.clone());
                }
                result(outcome)
            })
            .collect();
        (results, changed)
    }

    /// `set_parameters_atomically`: all of `params` or none; the result and what changed.
    pub fn set_atomically(
        &mut self,
        params: &[raw::Parameter],
    ) -> (raw::SetParametersResult, Vec<raw::Parameter>) {
        let outcome = self.change(params);
        let changed = if outcome.is_ok() {
            params.to_vec()
        } else {
            Vec::new()
        };
        (result(outcome), changed)
    }
}

/// The running services of one node (module docs, step 2); dropping it stops them.
pub struct ParamServices {
    tasks: Vec<JoinHandle<()>>,
}

impl Drop for ParamServices {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

type Shared = Arc<Mutex<ParamState>>;

fn lock(state: &Shared) -> std::sync::MutexGuard<'_, ParamState> {
    state.lock().unwrap_or_else(PoisonError::into_inner)
}

/// The system clock, ns since the Unix epoch (an event's stamp, as rclcpp's without sim time).
fn system_nanos() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
}

/// Publishes the accepted change `changed` of node `fqn` on `/parameter_events`.
fn publish_event(events: &Publisher<raw::ParameterEvent>, fqn: &str, changed: Vec<raw::Parameter>) {
    if changed.is_empty() {
        return;
    }
    let event = raw::ParameterEvent {
        stamp: ros2_client::builtin_interfaces::Time::from_nanos(system_nanos()),
        node: fqn.to_string(),
        new_parameters: Vec::new(),
        changed_parameters: changed,
        deleted_parameters: Vec::new(),
    };
    if let Err(e) = events.publish(event) {
        log::warn!("parameters: cannot publish /parameter_events: {e:?}");
    }
}

impl ParamServices {
    /// Serves `state` as the parameters of the node `fqn` (its fully qualified name) on
    /// `node`, in both mappings; tasks on the current tokio runtime.
    pub fn start(
        context: &Context,
        node: &mut Node,
        fqn: &str,
        state: ParamState,
    ) -> Result<ParamServices, ParticipantError> {
        let runtime = tokio::runtime::Handle::try_current()
            .map_err(|e| create_error("parameter services (no tokio runtime)", e))?;
        let state: Shared = Arc::new(Mutex::new(state));
        let events = Arc::new(
            node.create_publisher::<raw::ParameterEvent>(
                &context.get_parameter_events_topic(),
                None,
            )
            .map_err(|e| create_error("publisher /parameter_events", format!("{e:?}")))?,
        );
        let mut tasks = Vec::new();
        for mapping in [ServiceMapping::Enhanced, ServiceMapping::Cyclone] {
            let mut server = Servers {
                node,
                fqn,
                mapping,
                runtime: &runtime,
                tasks: &mut tasks,
            };
            let s = state.clone();
            server.spawn(
                "list_parameters",
                "ListParameters",
                move |r: ListParametersRequest| ListParametersResponse {
                    result: lock(&s).list(&r),
                },
            )?;
            let s = state.clone();
            server.spawn(
                "get_parameters",
                "GetParameters",
                move |r: GetParametersRequest| GetParametersResponse {
                    values: lock(&s).get(&r.names),
                },
            )?;
            let s = state.clone();
            server.spawn(
                "get_parameter_types",
                "GetParameterTypes",
                move |r: GetParameterTypesRequest| GetParameterTypesResponse {
                    values: lock(&s).types(&r.names),
                },
            )?;
            let s = state.clone();
            server.spawn(
                "describe_parameters",
                "DescribeParameters",
                move |r: DescribeParametersRequest| DescribeParametersResponse {
                    values: lock(&s).describe(&r.names),
                },
            )?;
            let (s, e, name) = (state.clone(), events.clone(), fqn.to_string());
            server.spawn(
                "set_parameters",
                "SetParameters",
                move |r: SetParametersRequest| {
                    let (results, changed) = lock(&s).set(&r.parameter);
                    publish_event(&e, &name, changed);
                    SetParametersResponse { results }
                },
            )?;
            let (s, e, name) = (state.clone(), events.clone(), fqn.to_string());
            server.spawn(
                "set_parameters_atomically",
                "SetParametersAtomically",
                move |r: SetParametersRequest| {
                    let (result, changed) = lock(&s).set_atomically(&r.parameter);
                    publish_event(&e, &name, changed);
                    SetParametersAtomicallyResponse { result }
                },
            )?;
        }
        Ok(ParamServices { tasks })
    }
}

/// Creates the servers of one mapping and their tasks.
struct Servers<'a> {
    node: &'a mut Node,
    fqn: &'a str,
    mapping: ServiceMapping,
    runtime: &'a tokio::runtime::Handle,
    tasks: &'a mut Vec<JoinHandle<()>>,
}

impl Servers<'_> {
    fn spawn<Req, Resp>(
        &mut self,
        service: &str,
        type_name: &str,
        answer: impl FnMut(Req) -> Resp + Send + 'static,
    ) -> Result<(), ParticipantError>
    where
        Req: Message + Clone + Send + Sync + 'static,
        Resp: Message + Send + Sync + 'static,
    {
        let what = format!("{}/{service}", self.fqn.trim_end_matches('/'));
        let name = TopicName::new(&what).map_err(|e| create_error(format!("service {what}"), e))?;
        let server = create_server_in::<Req, Resp>(
            self.node,
            self.mapping,
            &name,
            &ServiceTypeName::new("rcl_interfaces", type_name),
            &qos::SERVICES,
        )?;
        let label = format!("parameters: {what} ({:?} mapping)", self.mapping);
        self.tasks
            .push(self.runtime.spawn(serve_requests(server, label, answer)));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::range::Range;
    use crate::ros::params::DefaultValue;

    const TABLE: [ParamSpec; 3] = [
        ParamSpec {
            name: "max_speed",
            kind: ParamKind::Double,
            default: DefaultValue::Double(1.0),
            range: Some(Range::open_closed(0.0, 10.0)),
            dynamic: true,
            doc: "Speed cap, m/s.",
        },
        ParamSpec {
            name: "max_humans",
            kind: ParamKind::Int,
            default: DefaultValue::Int(20),
            range: Some(Range::closed(1.0, 1000.0)),
            dynamic: false,
            doc: "Humans the policy sees.",
        },
        ParamSpec {
            name: "limits.max_accel",
            kind: ParamKind::Double,
            default: DefaultValue::Double(2.0),
            range: Some(Range::POSITIVE),
            dynamic: true,
            doc: "Acceleration cap, m/s².",
        },
    ];

    fn p(name: &str, value: ros2_client::ParameterValue) -> raw::Parameter {
        raw::Parameter {
            name: name.into(),
            value: value.into(),
        }
    }

    /// A state whose node refuses `max_speed` above 5 (a cross-field rule of its own) and
    /// records what it took.
    fn state() -> (ParamState, Arc<Mutex<Vec<f64>>>) {
        let taken = Arc::new(Mutex::new(Vec::new()));
        let t = taken.clone();
        let apply: ApplyParams = Box::new(move |set: &ParamSet| {
            let v = set.double("max_speed").map_err(|e| e.to_string())?;
            if v > 5.0 {
                return Err(format!("max_speed {v} is more than this base can do"));
            }
            t.lock().unwrap().push(v);
            Ok(())
        });
        (
            ParamState::new(ParamSet::new(&TABLE).unwrap(), apply),
            taken,
        )
    }

    #[test]
    fn descriptors_carry_description_range_and_read_only() {
        let (s, _) = state();
        let d = s.describe(&["max_speed".into(), "max_humans".into()]);
        assert_eq!(d.len(), 2);
        assert_eq!(
            (d[0].r#type, d[0].read_only),
            (raw::ParameterType::DOUBLE, false)
        );
        assert_eq!(d[0].description, "Speed cap, m/s.");
        let r = &d[0].floating_point_range[0];
        assert_eq!((r.from_value, r.to_value, r.step), (0.0, 10.0, 0.0));
        assert!(
            d[0].additional_constraints.contains("(0, 10]"),
            "{}",
            d[0].additional_constraints
        );
        assert!(d[0].integer_range.is_empty());
        assert_eq!(
            (d[1].r#type, d[1].read_only),
            (raw::ParameterType::INTEGER, true)
        );
        let r = &d[1].integer_range[0];
        assert_eq!((r.from_value, r.to_value), (1, 1000));
        assert!(d[1].additional_constraints.contains("start only"));
        // An infinite end is left unbounded, an unknown name empties the answer.
        let d = s.describe(&["limits.max_accel".into()]);
        assert_eq!(d[0].floating_point_range[0].to_value, f64::MAX);
        assert!(s.describe(&["max_speed".into(), "nope".into()]).is_empty());
        // use_sim_time is always there, static.
        assert!(s.describe(&["use_sim_time".into()])[0].read_only);
    }

    #[test]
    fn list_get_and_types_follow_the_table() {
        use ros2_client::ParameterValue as P;
        let (s, _) = state();
        let all = s.list(&ListParametersRequest {
            prefixes: vec![],
            depth: 0,
        });
        for n in [
            "max_speed",
            "max_humans",
            "limits.max_accel",
            "use_sim_time",
        ] {
            assert!(all.names.iter().any(|x| x == n), "{n}: {:?}", all.names);
        }
        assert_eq!(all.prefixes, vec!["limits".to_string()]);
        let top = s.list(&ListParametersRequest {
            prefixes: vec![],
            depth: 1,
        });
        assert!(
            !top.names.iter().any(|x| x == "limits.max_accel"),
            "{:?}",
            top.names
        );
        let group = s.list(&ListParametersRequest {
            prefixes: vec!["limits".into()],
            depth: 0,
        });
        assert_eq!(group.names, vec!["limits.max_accel".to_string()]);
        let values = s.get(&["max_humans".into(), "nope".into()]);
        assert_eq!(P::from(values[0].clone()), P::Integer(20));
        assert_eq!(P::from(values[1].clone()), P::NotSet);
        assert_eq!(
            s.types(&["max_speed".into(), "nope".into()]),
            vec![raw::ParameterType::DOUBLE, raw::ParameterType::NOT_SET]
        );
    }

    #[test]
    fn sets_are_checked_applied_and_atomic_when_asked() {
        use ros2_client::ParameterValue as P;
        let (mut s, taken) = state();
        // One good, one out of range, one static, one refused by the node, one wrong type.
        let (results, changed) = s.set(&[
            p("max_speed", P::Double(0.5)),
            p("max_speed", P::Double(50.0)),
            p("max_humans", P::Integer(5)),
            p("max_speed", P::Double(7.0)),
            p("max_speed", P::String("fast".into())),
        ]);
        let ok: Vec<bool> = results.iter().map(|r| r.successful).collect();
        assert_eq!(ok, [true, false, false, false, false], "{results:?}");
        assert!(
            results[1].reason.contains("max_speed"),
            "{}",
            results[1].reason
        );
        assert!(
            results[2].reason.contains("static"),
            "{}",
            results[2].reason
        );
        assert!(
            results[3].reason.contains("more than this base"),
            "{}",
            results[3].reason
        );
        assert_eq!(changed.len(), 1);
        assert_eq!(s.params().double("max_speed").unwrap(), 0.5);
        assert_eq!(*taken.lock().unwrap(), vec![0.5]);
        // Atomically: one bad value and nothing changes, the node is not even asked.
        let (r, changed) = s.set_atomically(&[
            p("max_speed", P::Double(0.8)),
            p("limits.max_accel", P::Double(-1.0)),
        ]);
        assert!(!r.successful && changed.is_empty());
        assert_eq!(s.params().double("max_speed").unwrap(), 0.5);
        assert_eq!(taken.lock().unwrap().len(), 1);
        let (r, changed) = s.set_atomically(&[
            p("max_speed", P::Double(0.8)),
            p("limits.max_accel", P::Double(1.5)),
        ]);
        assert!(r.successful, "{}", r.reason);
        assert_eq!(changed.len(), 2);
        assert_eq!(s.params().double("limits.max_accel").unwrap(), 1.5);
        assert_eq!(*taken.lock().unwrap(), vec![0.5, 0.8]);
    }
}
