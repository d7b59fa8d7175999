//! Rendered outcome-map figures: the PNG's ink stays in the layout's boxes, cells tile the
//! plot in their colours, marks are rings, the SVG carries labels, legend and colours.

mod map_fixtures;

use accrete_output::colour::viridis;
use accrete_output::outcome_map::*;
use map_fixtures::*;

/// The boxes are where the ink is: in the PNG every pixel that is not white lies on the
/// plot (with its axis lines and tick marks), in a text box or in the legend.
#[test]
fn png_ink_stays_inside_the_layout_boxes() {
    for fig in all_figures().into_iter().step_by(2) {
        let lay = layout(&fig).unwrap();
        let img = image::load_from_memory(&render_outcome_map_png(&fig).unwrap()).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (fig.width, fig.height));
        let p = lay.plot;
        let mut allowed = vec![
            Rect::new(p.x0 - 2 - lay.tick_len, p.y0 - 1, p.x1 + 1, p.y1 + 1 + lay.tick_len),
            Rect::new(lay.legend.x0 - 1, lay.legend.y0 - 1, lay.legend.x1 + 1, lay.legend.y1 + 1),
        ];
        // A pixel of anti-aliasing along the line either side.
        allowed.extend(lay.marks.iter().map(MarkRing::bounds));
        allowed.extend(lay.texts().iter().map(|t| match t.vertical {
            false => Rect::new(t.rect.x0 - 1, t.rect.y0, t.rect.x1 + 1, t.rect.y1),
            true => Rect::new(t.rect.x0, t.rect.y0 - 1, t.rect.x1, t.rect.y1 + 1),
        }));
        let mut stray = Vec::new();
        for (x, y, px) in img.enumerate_pixels() {
            let at = Rect::new(x as i32, y as i32, x as i32 + 1, y as i32 + 1);
            if px.0 != [255, 255, 255] && !allowed.iter().any(|r| r.contains(&at)) {
                stray.push((x, y));
            }
        }
        assert!(
            stray.is_empty(),
            "{} × {} {:?}: ink outside every box at {:?}",
            fig.width,
            fig.height,
            fig.title,
            &stray[..stray.len().min(20)]
        );
    }
}

/// Opened as an image: two cells side by side fill the plot's width in equal halves, in
/// their class colours.
#[test]
fn png_cells_tile_the_plot() {
    let fig = figure(vec![done(0, 0, "sticking", true), done(1, 0, "fragmentation", false)], 2, None);
    let lay = layout(&fig).unwrap();
    let png = render_outcome_map_png(&fig).unwrap();
    let img = image::load_from_memory(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1100, 760));
    let columns_of = |c: [u8; 3]| -> Vec<u32> {
        (lay.plot.x0 as u32..lay.plot.x1 as u32)
            .filter(|&x| (lay.plot.y0 as u32..lay.plot.y1 as u32).any(|y| img.get_pixel(x, y).0 == c))
            .collect()
    };
    let a = columns_of(class_colour("sticking"));
    let b = columns_of(class_colour("fragmentation"));
    let (a0, a1, b0, b1) = (a[0], *a.last().unwrap(), b[0], *b.last().unwrap());
    assert!(a1 < b0 && b0 - a1 <= 4, "cells are adjacent: {a0}..{a1} then {b0}..{b1}");
    let (wa, wb) = (a1 - a0, b1 - b0);
    assert!(wa.abs_diff(wb) <= 3, "equal widths {wa} and {wb}");
    assert!(wa + wb + 8 >= lay.plot.width() as u32, "the two cells fill the plot: {wa} + {wb} of {:?}", lay.plot);
    assert!(lay.plot.width() > 700, "{:?}", lay.plot);
    // The centre of the unsettled cell is its white ring's inside; the settled one's is its colour.
    let centre = |x0: u32, x1: u32, c: [u8; 3]| {
        let x = (x0 + x1) / 2;
        let rows: Vec<u32> = (0..img.height()).filter(|&y| img.get_pixel(x0 + 2, y).0 == c).collect();
        img.get_pixel(x, (rows[0] + rows[rows.len() - 1]) / 2).0
    };
    assert_eq!(centre(a0, a1, class_colour("sticking")), class_colour("sticking"));
    assert_eq!(centre(b0, b1, class_colour("fragmentation")), [255, 255, 255], "the unsettled cell is ringed");
}

/// In the PNG a mark is an open black ring with a white halo: the cell's colour at its
/// centre and inside it, black on the ring, white just outside; the legend has one entry
/// with the ring and the label (the default label when none is given).
#[test]
fn a_mark_is_a_ring_that_shows_the_cell_and_has_a_legend_entry() {
    for (w, h) in [(1100, 760), (340, 255)] {
        let mut fig = refined(Colouring::Class, w, h);
        fig.marks = vec![[20000.0, 600.0]];
        fig.mark_label = DEFAULT_MARK_LABEL.into();
        let lay = layout(&fig).unwrap();
        let m = lay.marks[0];
        let img = image::load_from_memory(&render_outcome_map_png(&fig).unwrap()).unwrap().to_rgb8();
        let at = |dx: i32, dy: i32| img.get_pixel((m.centre.0 + dx) as u32, (m.centre.1 + dy) as u32).0;
        let cell = fig.cells.iter().find(|c| (c.ix, c.iy) == (8, 2)).unwrap();
        let colour = cell_colour(&fig, None, cell);
        assert_eq!(at(0, 0), colour, "{w} × {h}: the cell's colour inside the ring");
        for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
            let (r, out) = (m.radius, m.radius + m.width / 2 + 1);
            assert_eq!(at(dx * r, dy * r), [0, 0, 0], "{w} × {h}: black on the ring {m:?}");
            assert_eq!(at(dx * out, dy * out), [255, 255, 255], "{w} × {h}: the white halo {m:?}");
            let inside = m.radius - (m.width as f64 / 2.0 + MarkRing::HALO).ceil() as i32 - 1;
            assert_eq!(at(dx * inside, dy * inside), colour, "{w} × {h}: the colour inside {m:?}");
        }
        assert!(m.radius >= 6, "{w} × {h}: {m:?} is large enough to see");
        let e = lay.entries.last().unwrap();
        assert_eq!((e.mark, e.text.text.as_str()), (Mark::Target, DEFAULT_MARK_LABEL));
        let c = ((e.swatch.x0 + e.swatch.x1) / 2, (e.swatch.y0 + e.swatch.y1) / 2);
        let black = (0..e.swatch.height())
            .filter(|&dy| img.get_pixel(c.0 as u32, (e.swatch.y0 + dy) as u32).0 == [0, 0, 0])
            .count();
        assert!(black >= 2, "{w} × {h}: the legend's ring is drawn in {:?}", e.swatch);
        assert_eq!(img.get_pixel(c.0 as u32, c.1 as u32).0, e.rgb, "an open ring on the swatch's grey");
        assert_ne!(e.rgb, [255, 255, 255], "a swatch that shows the halo");
        let svg = render_outcome_map_svg(&fig).unwrap();
        assert!(svg.contains(DEFAULT_MARK_LABEL) && svg.contains("<circle"), "{w} × {h}");
    }
    // No marks, no entry.
    let lay = layout(&study(Colouring::Class, 1100, 760)).unwrap();
    assert!(lay.marks.is_empty() && lay.entries.iter().all(|e| e.mark != Mark::Target));
}

#[test]
fn svg_has_labels_legend_and_colours() {
    let cells = vec![
        done(0, 0, "sticking", true),
        done(1, 0, "bouncing", true),
        MapCell { ix: 0, iy: 1, state: PointState::Failed, span: [1, 1], value: None },
        MapCell { ix: 1, iy: 1, state: PointState::Pending, span: [1, 1], value: None },
    ];
    let svg = render_outcome_map_svg(&figure(cells, 2, Some(2))).unwrap();
    for text in ["test map", "v [m/s]", "b [m]", "sticking", "bouncing", "failed", "not computed (yet)"] {
        assert!(svg.contains(text), "SVG lacks {text:?}");
    }
    for key in ["sticking", "bouncing"] {
        let c = class_colour(key);
        assert!(svg.to_uppercase().contains(&format!("#{:02X}{:02X}{:02X}", c[0], c[1], c[2])), "{key}");
    }
    let outside = figure(vec![done(2, 0, "sticking", true)], 2, None);
    assert!(render_outcome_map_svg(&outside).is_err(), "a cell outside the grid is refused");
}

/// Coloured by Q: cells in the viridis colour of their value on a log scale over the
/// values shown (as the dashboard), a colour bar labelled with the quantity and ticked
/// at powers of ten, failed and not computed points as in the class figure, computed
/// points without a value white; no class legend.
#[test]
fn a_quantity_is_drawn_on_a_colour_bar() {
    let fig = study(Colouring::Scale(q_scale()), 1200, 900);
    let lay = layout(&fig).unwrap();
    let bar = lay.colour_bar.as_ref().expect("a colour bar");
    let limits = bar.limits.unwrap();
    assert!(
        limits.log && (limits.lo - (-3.0)).abs() < 1e-9 && (limits.hi - 800e-3f64.log10()).abs() < 1e-9,
        "{limits:?}"
    );
    let ticks: Vec<f64> = bar.ticks.iter().map(|t| t.value).collect();
    assert_eq!(ticks, [1e-3, 1e-2, 1e-1], "{ticks:?}");
    assert_eq!(bar.label.iter().map(|t| t.text.as_str()).collect::<Vec<_>>().join(" "), "Q = E_kin,end / E_kin,start");
    let legend: Vec<&str> = lay.entries.iter().map(|e| e.text.text.as_str()).collect();
    assert_eq!(legend, ["failed", "not computed (yet)", NO_VALUE_LABEL, "not settled at the end"]);
    assert!(lay.legend_title.is_none(), "no class legend");

    let img = image::load_from_memory(&render_outcome_map_png(&fig).unwrap()).unwrap().to_rgb8();
    let count = |c: [u8; 3]| {
        let p = lay.plot;
        img.enumerate_pixels()
            .filter(|(x, y, px)| {
                p.contains(&Rect::new(*x as i32, *y as i32, *x as i32 + 1, *y as i32 + 1)) && px.0 == c
            })
            .count()
    };
    for c in &fig.cells {
        let expected = cell_colour(&fig, Some(&limits), c);
        match (&c.state, c.value) {
            (PointState::Done { .. }, Some(v)) => assert_eq!(expected, viridis(limits.position(v))),
            (PointState::Done { .. }, None) => assert_eq!(expected, NO_VALUE_RGB),
            (PointState::Failed, _) => assert_eq!(expected, PALETTE[PALETTE.len() - 2].rgb),
            (PointState::Pending, _) => assert_eq!(expected, PALETTE[PALETTE.len() - 1].rgb),
        }
        if expected != NO_VALUE_RGB {
            assert!(count(expected) > 500, "cell {c:?} in {expected:?}");
        }
    }
    // The ends of the map are on the bar.
    let b = bar.bar;
    assert_eq!(img.get_pixel((b.x0 + b.x1) as u32 / 2, b.y1 as u32 - 2).0, viridis(1.0 / (b.height() - 1) as f64));
    let svg = render_outcome_map_svg(&fig).unwrap();
    assert!(svg.contains("E_kin,start") && svg.contains("0.001"), "the SVG has the bar's label and ticks");
    // Degenerate: one value spans one decade from it; no value at all, no ticks.
    let one = q_scale().limits([0.2, 0.2]).unwrap();
    assert!((one.hi - one.lo - 1.0).abs() < 1e-12 && one.position(0.2) == 0.0);
    assert!(q_scale().limits([0.0, f64::NAN]).is_none(), "no positive value on a log scale");
    let m1 = ColourScale { label: "M".into(), log: false, range: Some((0.0, 1.0)) };
    assert_eq!(m1.limits([]).unwrap().position(0.25), 0.25, "a fixed range needs no values");
}

/// With `ACCRETE_FIGURE_DIR` set, the study figure at every paper size and colouring
/// goes there as PNG and SVG, to be looked at.
#[test]
fn sample_figures_for_looking_at() {
    let Some(dir) = std::env::var_os("ACCRETE_FIGURE_DIR") else { return };
    let dir = std::path::PathBuf::from(dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (k, fig) in all_figures().iter().enumerate() {
        let name = format!("{k:02}-{}x{}", fig.width, fig.height);
        std::fs::write(dir.join(format!("{name}.png")), render_outcome_map_png(fig).unwrap()).unwrap();
        std::fs::write(dir.join(format!("{name}.svg")), render_outcome_map_svg(fig).unwrap()).unwrap();
    }
}
