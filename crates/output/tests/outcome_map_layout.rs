//! The layout of outcome-map figures: at every paper size and colouring nothing overlaps,
//! titles fit, tick labels thin out, marks land at their values.

mod map_fixtures;

use accrete_output::outcome_map::*;
use map_fixtures::*;

/// Issue 18 §5: at a paper column (340 × 255) up to 1200 × 900, nothing overlaps and
/// nothing is cut: every text inside the figure, no two texts (tick labels included)
/// sharing a pixel, none on the plot, the legend off the plot and inside the figure.
#[test]
fn layout_keeps_everything_apart_at_paper_sizes() {
    for fig in all_figures() {
        let lay = layout(&fig).unwrap();
        let what = format!("{} × {}, {:?}, {:?}", fig.width, fig.height, fig.title, fig.colouring);
        let frame = lay.frame();
        for t in &lay.title {
            assert!(frame.contains(&t.rect), "{what}: title {t:?} is cut");
        }
        let texts = lay.texts();
        for (i, a) in texts.iter().enumerate() {
            assert!(frame.contains(&a.rect), "{what}: {a:?} is outside the figure");
            assert!(!a.rect.overlaps(&lay.plot), "{what}: {a:?} is on the plot {:?}", lay.plot);
            assert!(a.size >= 10, "{what}: {a:?} is too small to read");
            for b in &texts[i + 1..] {
                assert!(!a.rect.overlaps(&b.rect), "{what}: {a:?} overlaps {b:?}");
            }
        }
        for pair in lay.x_ticks.windows(2) {
            assert!(pair[0].1.rect.x1 < pair[1].1.rect.x0, "{what}: x tick labels touch: {pair:?}");
        }
        assert!(!lay.legend.overlaps(&lay.plot), "{what}: legend {:?} on the plot {:?}", lay.legend, lay.plot);
        assert!(frame.contains(&lay.legend), "{what}: legend {:?} cut", lay.legend);
        for e in &lay.entries {
            assert!(lay.legend.contains(&e.swatch) && lay.legend.contains(&e.text.rect), "{what}: {e:?}");
            assert!(e.more.iter().all(|t| lay.legend.contains(&t.rect)), "{what}: {e:?}");
            assert!(!e.swatch.overlaps(&lay.plot));
            for t in &texts {
                assert!(!e.swatch.overlaps(&t.rect), "{what}: swatch {e:?} under {t:?}");
            }
        }
        if let Some(bar) = &lay.colour_bar {
            assert!(lay.legend.contains(&bar.bar) && !bar.bar.overlaps(&lay.plot), "{what}");
            assert!(!bar.ticks.is_empty(), "{what}: the colour bar has tick labels");
            for t in &texts {
                assert!(!bar.bar.overlaps(&t.rect), "{what}: the colour bar is under {t:?}");
            }
        }
        // Marks: one ring each, inside the figure, under no text, with one legend entry.
        assert_eq!(lay.marks.len(), fig.marks.len(), "{what}");
        for m in &lay.marks {
            assert!(frame.contains(&m.bounds()) && !lay.legend.overlaps(&m.bounds()), "{what}: ring {m:?}");
            for t in &texts {
                assert!(!m.bounds().overlaps(&t.rect), "{what}: ring {m:?} under {t:?}");
            }
        }
        let targets: Vec<&LegendEntry> = lay.entries.iter().filter(|e| e.mark == Mark::Target).collect();
        assert_eq!(targets.len(), usize::from(!fig.marks.is_empty()), "{what}");
        if let Some(e) = targets.first() {
            let text: Vec<&str> = std::iter::once(&e.text).chain(&e.more).map(|t| t.text.as_str()).collect();
            assert!(text.join(" ").starts_with(&fig.mark_label[..10]), "{what}: {text:?}");
        }
        // The map is still a map: labelled on both axes, cells of a few pixels at least.
        assert!(!lay.x_ticks.is_empty() && (fig.y.is_none() || !lay.y_ticks.is_empty()), "{what}");
        let rows = fig.y.as_ref().map_or(1, |y| y.values.len()) as i32;
        assert!(lay.plot.width() >= 80 && lay.plot.height() >= 10 * rows.min(6), "{what}: plot {:?}", lay.plot);
        assert!(!lay.x_desc.is_empty() && lay.title.len() <= 2, "{what}");
    }
}

/// Issue 19, item 6 (then at 640 × 480): a long title wraps or shrinks to fit, labels of
/// many values thin out, and below the smallest size a figure is refused.
#[test]
fn titles_fit_and_labels_thin_out() {
    let mut fig = figure((0..20).map(|i| done(i, 0, "sticking", true)).collect(), 20, Some(1));
    fig.title = "study series 1 at low resolution: speed × impact parameter, 1000 particles".into();
    (fig.width, fig.height) = (340, 255);
    let lay = layout(&fig).unwrap();
    assert_eq!(lay.title.len(), 2, "wrapped: {:?}", lay.title);
    assert_eq!(lay.title.iter().map(|t| t.text.as_str()).collect::<Vec<_>>().join(" "), fig.title, "nothing cut");
    assert!(lay.x_ticks.len() < 20 && lay.x_ticks.len() >= 3, "{:?}", lay.x_ticks);
    let png = render_outcome_map_png(&fig).unwrap();
    let img = image::load_from_memory(&png).unwrap().to_rgb8();
    let inked = |x: u32| (0..lay.title[1].rect.y1 as u32).any(|y| img.get_pixel(x, y).0 != [255, 255, 255]);
    let columns: Vec<u32> = (0..img.width()).filter(|&x| inked(x)).collect();
    assert!(columns[0] > 4 && *columns.last().unwrap() < img.width() - 5, "title within the figure: {columns:?}");
    // A title too long for two lines ends in an ellipsis.
    fig.title = fig.title.repeat(4);
    let lay = layout(&fig).unwrap();
    assert_eq!(lay.title.len(), 2);
    assert!(lay.title[1].text.ends_with('…'), "{:?}", lay.title);
    // 20 labels 50 px wide on 300 px: every 4th, 60 px apart.
    assert_eq!(tick_stride(20, 50, 300, 0), 4);
    assert_eq!(tick_stride(20, 50, 300, 3), 6, "a multiple of a refined axis's stride");
    assert_eq!(tick_stride(3, 50, 900, 0), 1);
    fig.width = MIN_WIDTH - 1;
    assert!(render_outcome_map_png(&fig).is_err(), "below the smallest size");
}

/// Marks go where their values are: at a cell's values on that cell's centre (a coarse
/// cell of a refined map, drawn under finer ones, included), halfway in the logarithm
/// between two values of a log axis halfway between their cells, halfway in the value
/// on a linear axis; values outside an axis are refused.
#[test]
fn marks_land_where_their_values_are() {
    let centre = |r: Rect| ((r.x0 + r.x1) / 2, (r.y0 + r.y1) / 2);
    let near = |a: (i32, i32), b: (i32, i32)| (a.0 - b.0).abs() <= 1 && (a.1 - b.1).abs() <= 1;
    let mut fig = study(Colouring::Class, 1100, 760);
    let (x, y) = (fig.x.values.clone(), fig.y.as_ref().unwrap().values.clone());
    fig.marks = vec![[x[3], y[2]], [2f64.sqrt(), 0.225], [x[0], y[6]], [x[8], y[0]]];
    let lay = layout(&fig).unwrap();
    let cell = |ix: usize, iy: usize| fig.cells.iter().find(|c| (c.ix, c.iy) == (ix, iy)).unwrap();
    assert!(near(lay.marks[0].centre, centre(lay.cell_box(cell(3, 2)))), "{:?}", lay.marks[0]);
    assert_eq!(lay.marks[0].centre, lay.cell_centre(cell(3, 2)));
    // √2 is halfway in log between 1 and 2 (columns 3 and 4); 0.225 halfway between 0.15 and 0.3.
    let (a, b) = (lay.cell_centre(cell(3, 1)), lay.cell_centre(cell(4, 2)));
    let half = lay.marks[1].centre;
    assert!((2 * half.0 - (a.0 + b.0)).abs() <= 2 && (2 * half.1 - (a.1 + b.1)).abs() <= 2, "{half:?}: {a:?} {b:?}");
    assert!((fig.x.position(2f64.sqrt()).unwrap() - 3.5).abs() < 1e-12);
    assert!((fig.y.as_ref().unwrap().position(0.225).unwrap() - 1.5).abs() < 1e-12);
    // The corners' values are the corner cells' centres.
    assert_eq!(lay.marks[2].centre, lay.cell_centre(cell(0, 6)));
    assert_eq!(lay.marks[3].centre, lay.cell_centre(cell(8, 0)));

    // A refined map: the coarse point (600, 6000) is the centre of its 2 × 2 cell, a refined
    // one the centre of its own cell, and halfway in log between 600 and 1095 (the level-1
    // value after it) is halfway between their columns.
    let mut fig = refined(Colouring::Class, 1100, 760);
    let v = fig.x.values.clone();
    fig.marks = vec![[600.0, 6000.0], [v[3], v[5]], [(600.0 * v[3]).sqrt(), 6000.0]];
    let lay = layout(&fig).unwrap();
    let coarse = fig.cells.iter().find(|c| (c.ix, c.iy) == (2, 6)).unwrap();
    let box_ = lay.cell_box(coarse);
    assert_eq!(box_.width(), lay.px(3.5) - lay.px(1.5), "two columns wide");
    assert!(near(lay.marks[0].centre, centre(box_)), "{:?} in {box_:?}", lay.marks[0]);
    let fine = fig.cells.iter().find(|c| (c.ix, c.iy) == (3, 5)).unwrap();
    assert!(near(lay.marks[1].centre, centre(lay.cell_box(fine))), "{:?}", lay.marks[1]);
    let (a, b) = (lay.px(2.5), lay.px(3.5));
    assert!((2 * lay.marks[2].centre.0 - (a + b)).abs() <= 1, "{:?} between {a} and {b}", lay.marks[2]);
    // Spans are per axis: a cell coarse along x only is one row high.
    let wide = MapCell { span: [2, 1], ..coarse.clone() };
    assert_eq!((lay.cell_box(&wide).width(), lay.cell_box(&wide).height()), (box_.width(), lay.py(6.0) - lay.py(7.0)));

    // Outside the values, or not a number: no place, and the figure is refused.
    assert_eq!(fig.x.position(199.0), None);
    assert_eq!(fig.x.position(f64::NAN), None);
    assert_eq!(fig.x.position(200_000.000_000_01), Some(12.0), "the ends, to rounding");
    assert_eq!(fig.x.range(), (200.0, 200_000.0));
    fig.marks.push([600.0, 3e5]);
    assert!(layout(&fig).is_err() && render_outcome_map_png(&fig).is_err());
}

#[test]
fn tick_values_read_cleanly() {
    assert_eq!(format_value(0.30000000000000004), "0.3");
    assert_eq!(format_value(20.0), "20");
    assert_eq!(format_value(600.0), "600");
    assert_eq!(format_value(0.0), "0");
    assert_eq!(format_value(1.5e-5), "1.5e-5");
    assert_eq!(format_value(123456.0), "1.235e5");
}
