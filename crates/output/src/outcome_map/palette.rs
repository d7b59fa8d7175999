//! The outcome classes' colours: the Okabe–Ito palette (Okabe & Ito 2008, "Color Universal
//! Design"), which stays distinguishable under the common colour-vision deficiencies.
//! [`PALETTE`] is the one table of them, keyed by the classifier's names
//! (`accrete_analysis::OutcomeClass::as_str`; a runner test checks the two agree): the
//! service serves it to the dashboard and the clients, so browser, clients and figures agree.

/// How one outcome class (or one state of a point) is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ClassStyle {
    /// The class's name, as results store it.
    pub key: &'static str,
    /// Legend text.
    pub label: &'static str,
    /// Fill colour (sRGB).
    pub rgb: [u8; 3],
}

/// Class colours, in legend order: the classes first, then the states of a point
/// ([`STATE_STYLES`]), which are not physics but need a colour too.
pub const PALETTE: &[ClassStyle] = &[
    ClassStyle { key: "sticking", label: "sticking", rgb: [0, 114, 178] },
    ClassStyle { key: "at_rest_without_sticking", label: "at rest, no sticking", rgb: [0, 158, 115] },
    ClassStyle { key: "bouncing", label: "bouncing", rgb: [230, 159, 0] },
    ClassStyle { key: "fragmentation", label: "fragmentation", rgb: [213, 94, 0] },
    ClassStyle { key: "not_a_collision", label: "not a collision", rgb: [153, 153, 153] },
    ClassStyle { key: "unresolved", label: "collision not over", rgb: [196, 196, 196] },
    ClassStyle { key: "unsettled", label: "unsettled", rgb: [240, 228, 66] },
    ClassStyle { key: "failed", label: "failed", rgb: [0, 0, 0] },
    ClassStyle { key: "pending", label: "not computed (yet)", rgb: [235, 235, 235] },
];

/// How many of [`PALETTE`]'s entries are classes.
const CLASSES: usize = 6;

/// The classes' entries of [`PALETTE`].
pub const CLASS_STYLES: &[ClassStyle] = PALETTE.split_at(CLASSES).0;

/// The states' entries of [`PALETTE`]: `unsettled`, `failed`, `pending`.
pub const STATE_STYLES: &[ClassStyle] = PALETTE.split_at(CLASSES).1;

/// The style of failed points.
pub const FAILED: ClassStyle = PALETTE[PALETTE.len() - 2];

/// The style of points not computed (yet).
pub const PENDING: ClassStyle = PALETTE[PALETTE.len() - 1];

/// Colours for class names that are in no table entry (a classifier newer than this
/// table, a sweep imported from one): two more Okabe–Ito colours, chosen by a byte sum so
/// that a class keeps its colour across figures and in the browser
/// (`crates/service/ui/common.js` does the same).
pub const FALLBACK: [[u8; 3]; 2] = [[86, 180, 233], [204, 121, 167]];

/// The style of a class (or state) by its exact name; `None` for one the table does not know.
pub fn class_style(class: &str) -> Option<&'static ClassStyle> {
    PALETTE.iter().find(|s| s.key == class)
}

/// The colour of a class name, with the [`FALLBACK`] for unknown ones.
pub fn class_colour(class: &str) -> [u8; 3] {
    class_style(class).map_or_else(|| fallback_colour(class), |s| s.rgb)
}

/// The [`FALLBACK`] colour of an unknown class name.
pub fn fallback_colour(class: &str) -> [u8; 3] {
    let sum: u32 = class.bytes().map(u32::from).sum();
    FALLBACK[(sum % FALLBACK.len() as u32) as usize]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_names_find_their_colours() {
        assert_eq!(class_colour("sticking"), [0, 114, 178]);
        assert_eq!(class_colour("at_rest_without_sticking"), [0, 158, 115]);
        assert_eq!((FAILED.key, PENDING.key), ("failed", "pending"));
        assert_eq!(class_style("at_rest"), None, "names match exactly");
        let unknown = class_colour("something_new");
        assert!(FALLBACK.contains(&unknown));
        assert_eq!(unknown, class_colour("something_new"), "stable");
    }

    #[test]
    fn palette_colours_are_distinct() {
        let all: Vec<[u8; 3]> = PALETTE.iter().map(|s| s.rgb).chain(FALLBACK).collect();
        for (i, a) in all.iter().enumerate() {
            assert!(!all[i + 1..].contains(a), "{a:?} is used twice");
        }
    }
}
