//! `camrl_nav`'s parameter services over loopback DDS (domain 23), called by ros2-client
//! clients in both service mappings — "Enhanced" (rmw_fastrtps, Jazzy's default) and
//! rmw_cyclonedds' — as `ros2 param describe / list / get / set` call them: descriptors carry
//! the table's description, range and read-only flag; a set through one mapping is what the
//! other reads, and what the robot then does; static and out-of-range values are refused.

use std::time::{Duration, Instant};

use camrl::nodes::nav::NAV_PARAMS;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParametersRequest,
    GetParametersResponse, ListParametersRequest, ListParametersResponse, SetParametersRequest,
    SetParametersResponse,
};
use ros2_client::{Client, Message, Name, ParameterValue, ServiceMapping, ServiceTypeName};

use super::harness::{fast, speed, Feeder, Rig, Scene, WAIT};

fn client<Req: Message + Clone + 'static, Resp: Message + 'static>(
    rig: &mut Rig,
    mapping: ServiceMapping,
    service: &str,
    type_name: &str,
) -> Client<Req, Resp> {
    rig.peer
        .node()
        .create_client::<Req, Resp>(
            mapping,
            &Name::new("/camrl_nav", service).expect("name"),
            &ServiceTypeName::new("rcl_interfaces", type_name),
            camrl::ros::qos::SERVICES,
            camrl::ros::qos::SERVICES,
        )
        .expect("client")
}

/// One call, retried until `WAIT` (the first ones may go out before discovery completes).
async fn call<Req: Message + Clone + 'static, Resp: Message + 'static>(
    c: &Client<Req, Resp>,
    request: Req,
) -> Resp {
    let end = Instant::now() + WAIT;
    while Instant::now() < end {
        let slice = Duration::from_millis(700);
        if let Ok(Ok(r)) = tokio::time::timeout(slice, c.async_call_service(request.clone())).await
        {
            return r;
        }
    }
    panic!("no answer within {WAIT:?}");
}

struct Clients {
    describe: Client<DescribeParametersRequest, DescribeParametersResponse>,
    get: Client<GetParametersRequest, GetParametersResponse>,
    list: Client<ListParametersRequest, ListParametersResponse>,
    set: Client<SetParametersRequest, SetParametersResponse>,
}

fn clients(rig: &mut Rig, m: ServiceMapping) -> Clients {
    Clients {
        describe: client(rig, m, "describe_parameters", "DescribeParameters"),
        get: client(rig, m, "get_parameters", "GetParameters"),
        list: client(rig, m, "list_parameters", "ListParameters"),
        set: client(rig, m, "set_parameters", "SetParameters"),
    }
}

fn param(name: &str, value: ParameterValue) -> raw::Parameter {
    raw::Parameter {
        name: name.into(),
        value: value.into(),
    }
}

async fn get(c: &Clients, name: &str) -> ParameterValue {
    let r = call(
        &c.get,
        GetParametersRequest {
            names: vec![name.into()],
        },
    )
    .await;
    ParameterValue::from(r.values[0].clone())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn parameters_are_described_listed_and_set_through_both_service_mappings() {
    const DOMAIN: u16 = 23;
    let mut rig = Rig::start(DOMAIN, &fast(&[]));
    let cmds = rig.cmd_vel();
    let fast_dds = clients(&mut rig, ServiceMapping::Enhanced);
    let cyclone = clients(&mut rig, ServiceMapping::Cyclone);
    let feeder = Feeder::start(&mut rig.peer, "", Scene::crossing());
    rig.peer.spin();

    // Descriptors from the table, through either mapping.
    for c in [&fast_dds, &cyclone] {
        let d = call(
            &c.describe,
            DescribeParametersRequest {
                names: vec!["max_speed".into(), "control_period".into()],
            },
        )
        .await
        .values;
        assert_eq!(d.len(), 2);
        let spec = NAV_PARAMS.iter().find(|s| s.name == "max_speed").unwrap();
        assert_eq!(d[0].description, spec.doc);
        assert!(!d[0].read_only);
        let r = &d[0].floating_point_range[0];
        assert_eq!((r.from_value, r.to_value), (0.0, 10.0));
        assert!(d[1].read_only, "control_period is static");
        let names = call(
            &c.list,
            ListParametersRequest {
                prefixes: vec![],
                depth: 0,
            },
        )
        .await
        .result
        .names;
        let mut want: Vec<&str> = NAV_PARAMS.iter().map(|s| s.name).collect();
        if !want.contains(&"use_sim_time") {
            want.push("use_sim_time");
        }
        let mut got: Vec<&str> = names.iter().map(String::as_str).collect();
        want.sort_unstable();
        got.sort_unstable();
        assert_eq!(got, want);
    }

    // The robot drives at its 1 m/s cap …
    let t0 = Instant::now();
    assert!(
        cmds.wait_since(t0, |c| c.iter().any(|(_, t)| speed(t) > 0.9))
            .await,
        "no command near 1 m/s"
    );
    // … a set through the Fast DDS mapping is what the Cyclone one reads, and the robot's cap.
    let r = call(
        &fast_dds.set,
        SetParametersRequest {
            parameter: vec![param("max_speed", ParameterValue::Double(0.4))],
        },
    )
    .await;
    assert!(r.results[0].successful, "{}", r.results[0].reason);
    assert_eq!(
        get(&cyclone, "max_speed").await,
        ParameterValue::Double(0.4)
    );
    // (Within a second the new cap has reached the control thread and the 2 m/s² limiter.)
    let t1 = Instant::now() + Duration::from_millis(1000);
    tokio::time::sleep(Duration::from_millis(2200)).await;
    let after: Vec<f64> = cmds.since(t1).iter().map(|(_, t)| speed(t)).collect();
    assert!(after.len() >= 3, "{after:?}");
    assert!(after.iter().all(|s| *s <= 0.4 + 1e-9), "{after:?}");

    // Static and out-of-range values are refused and change nothing.
    let period = get(&fast_dds, "control_period").await;
    assert_eq!(period, ParameterValue::Double(0.1), "the test rig's period");
    let r = call(
        &cyclone.set,
        SetParametersRequest {
            parameter: vec![
                param("control_period", ParameterValue::Double(0.25)),
                param("max_speed", ParameterValue::Double(50.0)),
            ],
        },
    )
    .await;
    assert!(!r.results[0].successful && r.results[0].reason.contains("static"));
    assert!(!r.results[1].successful && r.results[1].reason.contains("max_speed"));
    assert_eq!(
        get(&fast_dds, "max_speed").await,
        ParameterValue::Double(0.4)
    );
    assert_eq!(get(&fast_dds, "control_period").await, period);
    drop(feeder);
    rig.stop().await;
}
