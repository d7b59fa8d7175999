//! The query of a figure: size, what the colours show, marks and their label, and the map
//! drawn (`OutcomeQuery`), each checked with a message naming the parameter.

use accrete_output::outcome_map::{ColourScale, Colouring, DEFAULT_MARK_LABEL, MIN_HEIGHT, MIN_WIDTH};
use serde::{Deserialize, Serialize};
use utoipa::openapi::path::{Parameter, ParameterIn, ParameterStyle};
use utoipa::openapi::schema::{ArrayBuilder, Type};
use utoipa::{IntoParams, PartialSchema, ToSchema};

use super::super::outcomes::{self, OutcomeQuery};
use super::super::query;
use super::super::schemas::{fixed_axes_param, query_param, typed};
use crate::error::{ApiError, ApiResult};

/// Marks at most.
pub const MAX_MARKS: usize = 50;
/// Characters of `mark_label` at most.
pub const MAX_MARK_LABEL: usize = 80;
/// Width and height of a figure at most.
pub const MAX_SIZE: u32 = 4000;
/// Size of a figure unless asked.
pub const DEFAULT_WIDTH: u32 = 1100;
/// See [`DEFAULT_WIDTH`].
pub const DEFAULT_HEIGHT: u32 = 760;
/// A mark as the query gives it: `X,Y` or `X`, numbers with optional spaces round them.
const MARK_PATTERN: &str = r"^ *[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)? *(, *[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)? *)?$";
/// `mark_label`: one line, not blank.
const LABEL_PATTERN: &str =
    r"^[^\u0000-\u001f\u007f-\u009f]*[^\s\u0000-\u001f\u007f-\u009f][^\u0000-\u001f\u007f-\u009f]*$";

/// The query of a figure: its size in pixels, what the cells' colours show, and the map it
/// draws (which is always a map: `x` and `y` default to the sweep's first two axes; the
/// format is given by the path).
#[derive(Debug, Deserialize)]
pub struct FigureQuery {
    /// Pixels (PNG) or user units (SVG).
    #[serde(default, deserialize_with = "query::from_text")]
    pub width: Option<u32>,
    /// See `width`.
    #[serde(default, deserialize_with = "query::from_text")]
    pub height: Option<u32>,
    /// What the cells' colours show.
    #[serde(default)]
    pub colour: FigureColour,
    /// Legend text of the marks.
    #[serde(default)]
    pub mark_label: Option<String>,
    /// `?mark=X,Y`, repeatable: points to ring, in axis values (`X` alone on a map over one
    /// axis). Taken from the query by [`parse_figure_query`] before the rest is read (serde
    /// would take a repeated parameter for a duplicate).
    #[serde(skip)]
    pub marks: Vec<Vec<f64>>,
    /// The map drawn.
    #[serde(flatten)]
    pub map: OutcomeQuery,
}

/// The parameters of a figure in the OpenAPI document, with the bounds [`parse_figure_query`]
/// and the size checks apply.
impl IntoParams for FigureQuery {
    fn into_params(_: impl Fn() -> Option<ParameterIn>) -> Vec<Parameter> {
        let axis = || typed(Type::String).min_length(Some(1));
        let size = |min: u32, default: u32| {
            typed(Type::Integer).minimum(Some(min)).maximum(Some(MAX_SIZE)).default(Some(default.into()))
        };
        let mut mark = query_param(
            "mark",
            ArrayBuilder::new().items(typed(Type::String).pattern(Some(MARK_PATTERN))).max_items(Some(MAX_MARKS)),
            Some(MARK_DESCRIPTION),
        );
        mark.style = Some(ParameterStyle::Form);
        mark.explode = Some(true);
        let label = typed(Type::String)
            .min_length(Some(1))
            .max_length(Some(MAX_MARK_LABEL))
            .pattern(Some(LABEL_PATTERN))
            .default(Some(DEFAULT_MARK_LABEL.into()));
        let mut colour = FigureColour::schema();
        if let utoipa::openapi::RefOr::T(utoipa::openapi::Schema::Object(o)) = &mut colour {
            o.default = Some(serde_json::to_value(FigureColour::default()).expect("a name"));
            o.description = None;
        }
        vec![
            query_param("x", axis(), Some("Axis along x (default: the first axis)")),
            query_param("y", axis(), Some("Axis along y (default: the second axis, if any)")),
            query_param("width", size(MIN_WIDTH, DEFAULT_WIDTH), Some("Pixels (PNG) or user units (SVG), from 320")),
            query_param("height", size(MIN_HEIGHT, DEFAULT_HEIGHT), Some("Pixels (PNG) or user units (SVG), from 240")),
            query_param("colour", colour, Some(COLOUR_DESCRIPTION)),
            mark,
            query_param("mark_label", label, Some(LABEL_DESCRIPTION)),
            fixed_axes_param(),
        ]
    }
}

const COLOUR_DESCRIPTION: &str = "What the cells' colours show, by the dashboard's names: `class` (outcome class, \
    class legend), `q` (Q = E_kin,end / E_kin,start, log scale), `density` (the largest remnant's density ρ in \
    kg/m³, linear over the values shown), `m1` (the largest remnant's mass fraction M₁/M, 0 to 1). The scales are \
    viridis with a colour bar; failed and not computed points keep their class colours, computed points without a \
    value are white. Another value is a 422 naming `colour`.";
const MARK_DESCRIPTION: &str = "A reference point to ring on the map (e.g. a study's own runs), repeatable: \
    `mark=X,Y` in the map's axis values (`X` alone on a map over one axis), at most 50. Each is drawn at its values, \
    interpolated between grid values in the axis's scale (a refined axis's refinement scale, else logarithmic where \
    the values are log-spaced), as a black ring with a white halo that leaves the cell's colour to be seen, with one \
    legend entry (`mark_label`). A mark outside an axis's values is a 422 naming `mark` and giving the range; so are \
    numbers that do not parse or are not finite, the wrong count for the map's axes, and more than 50 marks.";
const LABEL_DESCRIPTION: &str = "Legend text of the marks: one line (no control characters, not blank), at most 80 \
    characters; needs `mark`. Another is a 422 naming `mark_label`.";

/// The query of a figure: every `mark` parameter parsed (at most [`MAX_MARKS`], finite
/// numbers), `mark_label` checked, the rest read as [`FigureQuery`].
pub fn parse_figure_query(raw: &str) -> ApiResult<FigureQuery> {
    let mut marks = Vec::new();
    let mut rest = form_urlencoded::Serializer::new(String::new());
    for (key, value) in form_urlencoded::parse(raw.as_bytes()) {
        if key == "mark" {
            marks.push(value.into_owned());
        } else {
            rest.append_pair(&key, &value);
        }
    }
    let mut q: FigureQuery = query::parse(&rest.finish())?;
    if marks.len() > MAX_MARKS {
        return Err(ApiError::invalid("mark", format!("at most {MAX_MARKS} marks per figure (got {})", marks.len())));
    }
    q.marks = marks.iter().enumerate().map(|(k, text)| parse_mark(k, text)).collect::<ApiResult<_>>()?;
    if let Some(label) = &q.mark_label {
        let n = label.chars().count();
        if n > MAX_MARK_LABEL {
            return Err(ApiError::invalid(
                "mark_label",
                format!("must be at most {MAX_MARK_LABEL} characters (got {n})"),
            ));
        }
        if label.chars().all(char::is_whitespace) || label.chars().any(char::is_control) {
            return Err(ApiError::invalid("mark_label", "must be one line of text (not empty, no control characters)"));
        }
        if q.marks.is_empty() {
            return Err(ApiError::invalid("mark_label", "needs `mark` as well (it labels the marks in the legend)"));
        }
    }
    Ok(q)
}

/// Mark `k` (from 0) of the query: `X,Y` or `X`, finite numbers (spaces round them are
/// allowed, as the document's pattern allows them).
fn parse_mark(k: usize, text: &str) -> ApiResult<Vec<f64>> {
    let bad = |why: String| ApiError::invalid("mark", format!("mark {} (`{text}`): {why}", k + 1));
    let parts: Vec<&str> = text.split(',').map(|p| p.trim_matches(' ')).collect();
    if parts.len() > 2 || parts.iter().any(|p| p.is_empty()) {
        return Err(bad(
            "must be `X,Y`, the point's values on the map's x and y axes (`X` on a map over one axis)".into()
        ));
    }
    parts
        .iter()
        .map(|p| match p.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) => Err(bad(format!("`{p}` is not a finite number"))),
            Err(_) => Err(bad(format!("`{p}` is not a number"))),
        })
        .collect()
}

/// `?colour=`: the dashboard's "colour by" choices, by the same names (`MEASURES` in
/// `ui/common.js`), drawn on the same scales: Q on a log scale, the remnant density linear over
/// the values shown, M₁/M linear from 0 to 1, all in viridis.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize, ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum FigureColour {
    /// Outcome class, with the class legend (the default).
    #[default]
    Class,
    /// Q = E_kin,end / E_kin,start.
    Q,
    /// The largest remnant's density.
    Density,
    /// The largest remnant's mass fraction M₁/M.
    M1,
}

impl FigureColour {
    pub(super) fn colouring(self) -> Colouring {
        let scale = |label: &str, log: bool, range: Option<(f64, f64)>| {
            Colouring::Scale(ColourScale { label: label.to_string(), log, range })
        };
        match self {
            FigureColour::Class => Colouring::Class,
            // Spaces round the slash let a narrow legend break the label there.
            FigureColour::Q => scale("Q = E_kin,end / E_kin,start", true, None),
            FigureColour::Density => scale("remnant density ρ [kg/m³]", false, None),
            FigureColour::M1 => scale("largest remnant M₁/M", false, Some((0.0, 1.0))),
        }
    }

    pub(super) fn value(self, c: &outcomes::MapCellView) -> Option<f64> {
        match self {
            FigureColour::Class => None,
            FigureColour::Q => c.q,
            FigureColour::Density => c.largest_remnant_density,
            FigureColour::M1 => c.largest_remnant_mass_fraction,
        }
    }
}

pub(super) fn size_param(value: Option<u32>, name: &str, default: u32, max: u32, min: u32) -> ApiResult<u32> {
    match value {
        None => Ok(default),
        Some(n) if (min..=max).contains(&n) => Ok(n),
        Some(_) => Err(ApiError::invalid(name, format!("must be an integer from {min} to {max} (pixels)"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colour_takes_the_dashboards_names() {
        use crate::api::query::parse;
        for (name, colour) in [
            ("class", FigureColour::Class),
            ("q", FigureColour::Q),
            ("density", FigureColour::Density),
            ("m1", FigureColour::M1),
        ] {
            let q: FigureQuery = parse(&format!("colour={name}&x=v&b=0.5")).unwrap();
            assert_eq!((q.colour, q.map.x.as_deref(), q.map.fixed.len()), (colour, Some("v"), 1), "{name}");
        }
        assert_eq!(parse::<FigureQuery>("x=v").unwrap().colour, FigureColour::Class, "by class unless asked");
        let e = parse::<FigureQuery>("colour=nonsense").unwrap_err();
        assert_eq!((e.status.as_u16(), e.field.as_deref()), (422, Some("colour")), "{}", e.message);
        for name in ["class", "q", "density", "m1"] {
            assert!(e.message.contains(name), "the message lists {name}: {}", e.message);
        }
        assert!(matches!(FigureColour::Q.colouring(), Colouring::Scale(ColourScale { log: true, .. })));
    }

    /// `mark=X,Y` is repeatable; numbers that do not parse or are not finite, more than 50
    /// marks and a label too long are 422s naming the parameter.
    #[test]
    fn marks_are_parsed_and_checked() {
        let q =
            parse_figure_query("x=sigma0&mark=600,6000&mark=%206e4%20,%206000&mark_label=study%20runs&t0=600").unwrap();
        assert_eq!(q.marks, [vec![600.0, 6000.0], vec![60000.0, 6000.0]]);
        assert_eq!((q.mark_label.as_deref(), q.map.x.as_deref()), (Some("study runs"), Some("sigma0")));
        assert_eq!(q.map.fixed.len(), 1, "mark and mark_label fix no axis: {:?}", q.map.fixed);
        assert_eq!(parse_figure_query("mark=1e3").unwrap().marks, [vec![1000.0]], "one axis: X alone");
        assert!(parse_figure_query("width=800").unwrap().marks.is_empty());
        let many = vec!["mark=1,2"; MAX_MARKS + 1].join("&");
        assert_eq!(parse_figure_query(&many[..many.len() - 9]).unwrap().marks.len(), MAX_MARKS);
        let long = "x".repeat(MAX_MARK_LABEL);
        assert!(parse_figure_query(&format!("mark=1,2&mark_label={long}")).is_ok());
        let long_unicode = "Σ".repeat(MAX_MARK_LABEL);
        assert!(parse_figure_query(&format!("mark=1,2&mark_label={long_unicode}")).is_ok(), "characters, not bytes");
        for (query, field, says) in [
            ("mark=1,x", "mark", "`x` is not a number"),
            ("mark=1,2&mark=inf,2", "mark", "mark 2 (`inf,2`): `inf` is not a finite number"),
            ("mark=NaN,2", "mark", "not a finite number"),
            ("mark=1e999,2", "mark", "not a finite number"),
            ("mark=1,2,3", "mark", "`X,Y`"),
            ("mark=", "mark", "`X,Y`"),
            ("mark=1,", "mark", "`X,Y`"),
            (many.as_str(), "mark", "at most 50 marks"),
            (&format!("mark=1,2&mark_label={long}x"), "mark_label", "at most 80 characters (got 81)"),
            ("mark=1,2&mark_label=%20", "mark_label", "not empty"),
            ("mark=1,2&mark_label=a%0Ab", "mark_label", "control characters"),
            ("mark_label=runs", "mark_label", "needs `mark`"),
            ("mark=1,2&width=wide", "width", ""),
        ] {
            let e = parse_figure_query(query).unwrap_err();
            assert_eq!((e.status.as_u16(), e.field.as_deref()), (422, Some(field)), "{query}: {}", e.message);
            assert!(e.message.contains(says), "{query}: {}", e.message);
        }
    }

    #[test]
    fn a_figure_takes_its_size_and_passes_the_rest_to_the_map() {
        use crate::api::query::parse;
        let q: FigureQuery = parse("width=800&x=v&b=0.5").unwrap();
        assert_eq!((q.width, q.height, q.map.x.as_deref()), (Some(800), None, Some("v")));
        assert_eq!(q.map.fixed.len(), 1);
        let e = parse::<FigureQuery>("width=wide").unwrap_err();
        assert_eq!(e.field.as_deref(), Some("width"), "{}", e.message);
    }
}
