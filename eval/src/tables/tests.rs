use super::*;

fn group(successes: usize) -> GroupOutcomes {
    GroupOutcomes {
        n_policies: 1,
        by_condition: (0..30)
            .map(|i| {
                let j = if i < successes { 1.0 } else { 0.0 };
                ((Domain::Id, i), [j, 1.0, 0.0])
            })
            .collect(),
    }
}

#[test]
fn the_headline_states_both_rates_the_difference_and_the_study() {
    let groups = BTreeMap::from([
        ("model-guard".to_string(), group(28)),
        ("reactive-guard".to_string(), group(22)),
    ]);
    let lines = headline(&groups, 2000, 20_401_010);
    assert_eq!(lines.len(), 1, "FFB did not run: one contrast");
    let l = &lines[0];
    assert!(
        l.starts_with(
            "Model+guard 93.3 % vs Reactive+guard 73.3 % joint success in distribution (+20.0 pp ["
        ),
        "{l}"
    );
    assert!(
        l.contains("30 conditions") && l.ends_with("the study: +20.0 [+6.7, +33.4]"),
        "{l}"
    );
    assert!(headline(&BTreeMap::new(), 2000, 1).is_empty());
}
