//! Tests of the stream handler's query and client-message parsing (stream.rs).

use super::*;

#[test]
fn stream_options_parse_and_bad_values_name_the_field_and_the_choices() {
    let q = "fps=12&positions=q16changes&ids=delta&topology=compact&x=1";
    let Ok(o) = parse_query(Some(q)) else {
        panic!("{q} is valid")
    };
    assert_eq!(
        (o.fps, o.layout, o.ids_delta, o.compact_topology),
        (12, PositionLayout::Q16Changes, true, true)
    );
    for (q, field, error) in [
        (
            "positions=f16",
            "positions",
            "positions must be `f32`, `q16` or `q16changes`, got `f16`",
        ),
        ("ids=", "ids", "ids must be `full` or `delta`, got ``"),
        (
            "topology=small",
            "topology",
            "topology must be `full` or `compact`, got `small`",
        ),
    ] {
        let Err(e) = parse_query(Some(q)) else {
            panic!("{q} is not valid")
        };
        assert_eq!(
            (e.status, e.field.as_deref(), e.error.as_str()),
            (StatusCode::BAD_REQUEST, Some(field), error)
        );
    }
}

mod generated {
    //! Property: any query string gets the options its parameters ask for, or a 400 naming the
    //! first parameter with a bad value and quoting at most the start of it; never a panic.
    use super::super::{parse_query, PositionLayout, StreamOptions, DEFAULT_FPS, MAX_FPS};
    use proptest::prelude::*;

    /// Query strings per run (a fraction of a second).
    const CASES: u32 = 4000;

    fn key() -> impl Strategy<Value = String> {
        prop_oneof![
            4 => prop::sample::select(vec!["fps", "positions", "ids", "topology"]).prop_map(String::from),
            1 => prop::sample::select(vec!["token", "x", "", "FPS", "fps ", "ids[]"]).prop_map(String::from),
            1 => "[^&=]{0,12}",
        ]
    }

    fn value() -> impl Strategy<Value = String> {
        let named = vec![
            "f32",
            "q16",
            "q16changes",
            "full",
            "delta",
            "compact",
            "1",
            "30",
            "120",
            "0",
            "121",
            "-1",
            "+5",
            " 5",
            "1e2",
            "4294967296",
            "",
            "Q16",
        ];
        prop_oneof![
            4 => prop::sample::select(named).prop_map(String::from),
            2 => "[^&]{0,16}",
            1 => (0u64..u64::MAX).prop_map(|n| n.to_string()),
            1 => (1000usize..200_000).prop_map(|n| "9".repeat(n)),
        ]
    }

    /// What the query asks for, as docs/api.md states it: each known parameter's last value
    /// counts, and the first bad one is the error.
    fn expected(pairs: &[(String, Option<String>)]) -> Result<StreamOptions, &'static str> {
        let mut o = StreamOptions {
            fps: DEFAULT_FPS,
            layout: PositionLayout::F32,
            ids_delta: false,
            compact_topology: false,
        };
        for (k, v) in pairs {
            let v = v.as_deref().unwrap_or("");
            match k.as_str() {
                "fps" => match v.parse::<u32>() {
                    Ok(f) if (1..=MAX_FPS).contains(&f) => o.fps = f,
                    _ => return Err("fps"),
                },
                "positions" => match v {
                    "f32" => o.layout = PositionLayout::F32,
                    "q16" => o.layout = PositionLayout::Q16,
                    "q16changes" => o.layout = PositionLayout::Q16Changes,
                    _ => return Err("positions"),
                },
                "ids" => match v {
                    "full" | "delta" => o.ids_delta = v == "delta",
                    _ => return Err("ids"),
                },
                "topology" => match v {
                    "full" | "compact" => o.compact_topology = v == "compact",
                    _ => return Err("topology"),
                },
                _ => {}
            }
        }
        Ok(o)
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: CASES, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn any_query_string_gets_its_options_or_names_its_first_bad_parameter(
            pairs in prop::collection::vec((key(), prop::option::weighted(0.9, value())), 0..8),
        ) {
            let query: Vec<String> = pairs
                .iter()
                .map(|(k, v)| match v {
                    Some(v) => format!("{k}={v}"),
                    None => k.clone(),
                })
                .collect();
            let query = query.join("&");
            match (parse_query(Some(&query)), expected(&pairs)) {
                (Ok(got), Ok(want)) => prop_assert_eq!(got, want, "{}", query),
                (Err(e), Err(field)) => {
                    prop_assert_eq!(e.field.as_deref(), Some(field), "{}", query);
                    prop_assert!(e.error.len() <= 200, "{} chars: {:.120}", e.error.len(), e.error);
                }
                (got, want) => prop_assert!(false, "{:.200}: got {:?}, want {:?}", query, got.map_err(|e| e.error), want),
            }
        }
    }
}
