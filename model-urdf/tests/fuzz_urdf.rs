//! Property-based fuzzing of the URDF parser (`Chain::from_urdf_str`): arbitrary text, the
//! RRBot description truncated, and the RRBot description with its numbers replaced by junk
//! (NaN, infinities, negative masses, huge values, words). Always a chain or a typed
//! `UrdfError`, never a panic or an abort; a chain that is accepted gives finite dynamics or a
//! typed `DynamicsError`.

mod common;
use common::RRBOT_URDF;
use model_urdf::{Chain, RigidBodyModel};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// Byte ranges of the numbers inside attribute values (`value="1.0"`, `xyz="0 0 0.5"`).
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let (mut spans, mut in_attr, mut i) = (Vec::new(), false, 0);
    while i < b.len() {
        if b[i] == b'"' {
            in_attr = !in_attr;
            i += 1;
            continue;
        }
        let starts = b[i].is_ascii_digit() || b[i] == b'-' || b[i] == b'.';
        if in_attr && starts && (i == 0 || matches!(b[i - 1], b'"' | b' ')) {
            let s = i;
            while i < b.len() && !matches!(b[i], b'"' | b' ') {
                i += 1;
            }
            spans.push((s, i));
        } else {
            i += 1;
        }
    }
    spans
}

fn junk() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|f| format!("{f:?}")),
        prop::sample::select(vec![
            "nan", "NaN", "inf", "-inf", "1e308", "-1e308", "0", "-0", "-1", "1e-320", "abc", "",
            "1 2", "0x1", "1e999",
        ])
        .prop_map(str::to_string),
    ]
}

fn mutated_rrbot() -> impl Strategy<Value = String> {
    let spans = number_spans(RRBOT_URDF);
    let n = spans.len();
    prop::collection::vec((0..n, junk()), 1..4).prop_map(move |mut picks| {
        picks.sort_by_key(|p| std::cmp::Reverse(p.0));
        picks.dedup_by_key(|p| p.0);
        let mut text = RRBOT_URDF.to_string();
        for (k, v) in picks {
            text.replace_range(spans[k].0..spans[k].1, &v);
        }
        text
    })
}

/// An accepted chain gives finite dynamics at rest, or a typed error.
fn exercise(chain: Chain) {
    let model = RigidBodyModel::new(chain);
    let n = model.dof();
    let mut ws = model.workspace();
    let (q, qd, tau) = (vec![0.1; n], vec![0.0; n], vec![0.0; n]);
    let mut m = DMatrix::zeros(n, n);
    if model.mass_matrix(&mut ws, &q, &mut m).is_ok() {
        assert!(
            m.iter().all(|v| v.is_finite()),
            "accepted URDF, non-finite M: {m}"
        );
    }
    let mut qdd = vec![0.0; n];
    if model
        .forward_dynamics(&mut ws, &q, &qd, &tau, &mut qdd)
        .is_ok()
    {
        assert!(
            qdd.iter().all(|v| v.is_finite()),
            "accepted URDF, non-finite q̈: {qdd:?}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_text_is_a_chain_or_an_error(text in "(?s).{0,300}") {
        let _ = Chain::from_urdf_str(&text);
        let _ = Chain::from_urdf_str(&format!("<robot name=\"x\">{text}</robot>"));
    }

    #[test]
    fn truncated_rrbot_is_a_chain_or_an_error(cut in 0usize..RRBOT_URDF.len()) {
        let mut cut = cut;
        while !RRBOT_URDF.is_char_boundary(cut) {
            cut -= 1;
        }
        if let Ok(c) = Chain::from_urdf_str(&RRBOT_URDF[..cut]) {
            exercise(c);
        }
    }

    #[test]
    fn rrbot_with_junk_numbers_is_a_chain_or_an_error(text in mutated_rrbot()) {
        if let Ok(c) = Chain::from_urdf_str(&text) {
            exercise(c);
        }
    }
}

#[test]
fn the_spans_are_the_description_s_numbers() {
    let spans = number_spans(RRBOT_URDF);
    assert!(spans.len() > 20, "{}", spans.len());
    for (s, e) in spans {
        let t = &RRBOT_URDF[s..e];
        assert!(t.parse::<f64>().is_ok(), "`{t}` is not a number");
    }
}

/// Regression (found by `rrbot_with_junk_numbers_is_a_chain_or_an_error`): a finite but absurd
/// centre of mass (2e284 m) was accepted and the mass matrix came out NaN. Now refused.
#[test]
fn an_absurd_centre_of_mass_is_refused() {
    let from = r#"<origin xyz="0 0 0.45" rpy="0 0 0"/>
      <mass value="1"/>"#;
    assert!(RRBOT_URDF.contains(from));
    let text = RRBOT_URDF.replacen(
        from,
        r#"<origin xyz="2.0875915513138194e284 0 0.45" rpy="0 0 0"/>
      <mass value="1"/>"#,
        1,
    );
    let e = Chain::from_urdf_str(&text).unwrap_err().to_string();
    assert!(e.contains("1e9"), "{e}");
}
