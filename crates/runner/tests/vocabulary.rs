//! The words a run's result is stored and drawn under: the class and sub-label names are
//! their serde names (what `result.json` holds), and every class has its own colour.

use accrete_analysis::{OutcomeClass, SubLabel};
use accrete_output::outcome_map::{class_style, CLASS_STYLES};

#[test]
fn class_names_are_their_serde_names() {
    for class in OutcomeClass::ALL {
        assert_eq!(serde_json::to_value(class).unwrap(), class.as_str(), "{class:?}");
    }
    for label in [
        SubLabel::PerfectSticking,
        SubLabel::PartialSticking,
        SubLabel::AtRestWithoutSticking,
        SubLabel::StillApproaching,
        SubLabel::Separating,
        SubLabel::BouncingWithMassTransfer,
        SubLabel::Bouncing,
        SubLabel::MassTransfer,
        SubLabel::OneBodyDisrupted,
        SubLabel::Erosion,
        SubLabel::Fragmentation,
        SubLabel::SingleBody,
    ] {
        assert_eq!(serde_json::to_value(label).unwrap(), label.as_str(), "{label:?}");
    }
}

/// The palette's classes are exactly the classifier's, in the classifier's order.
#[test]
fn every_class_has_its_own_style() {
    let names: Vec<&str> = OutcomeClass::ALL.iter().map(OutcomeClass::as_str).collect();
    let styled: Vec<&str> = CLASS_STYLES.iter().map(|s| s.key).collect();
    assert_eq!(styled, names);
    for class in OutcomeClass::ALL {
        assert_eq!(class_style(class.as_str()).map(|s| s.key), Some(class.as_str()));
    }
}
