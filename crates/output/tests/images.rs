//! PNG figures: they decode, have the requested size, show the particles in the density
//! colours, respect painter's order, and the energy plot renders a real series.

mod common;

use std::path::PathBuf;

use accrete_output::colour::viridis;
use accrete_output::{
    render_density_png, render_energy_png, ImageOptions, OwnedSnapshot, PlotOptions, TimeSample, TimeSeries, View,
};

fn out_dir() -> PathBuf {
    // Kept after the test so a developer can look at the pictures.
    let dir = std::env::temp_dir().join("accrete-output-images");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Pixels within a small distance of `c`.
fn count_near(img: &image::RgbImage, c: [u8; 3]) -> usize {
    img.pixels().filter(|p| p.0.iter().zip(c).all(|(&a, b)| (a as i32 - b as i32).abs() <= 6)).count()
}

fn options(view: View) -> ImageOptions {
    ImageOptions {
        title: "two flattened discs".into(),
        subtitle: "t − t_contact = 0.662 s".into(),
        view,
        particle_radius: 0.04,
        density_range: Some((100.0, 140.0)),
        ..Default::default()
    }
}

#[test]
fn density_image_shows_both_bodies_in_their_colours() {
    let snap = common::two_discs(0.7);
    for (view, name) in [(View::Z, "z"), (View::Y, "y")] {
        let path = out_dir().join(format!("discs_view_{name}.png"));
        render_density_png(&path, &snap.view(), &options(view)).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (1100, 860));
        let low = count_near(&img, viridis(0.0));
        let high = count_near(&img, viridis(1.0));
        // Seen edge-on, each disc covers about 2.4 m × 0.4 m of the picture.
        assert!(low > 5_000, "view {name}: {low} pixels in the low-density colour");
        assert!(high > 5_000, "view {name}: {high} pixels in the high-density colour");
        let white = count_near(&img, [255, 255, 255]);
        assert!(white > img.width() as usize * img.height() as usize / 3, "mostly white background");
    }
}

#[test]
fn nearer_particles_cover_farther_ones() {
    // Two identical discs face-on behind each other along z; only the nearer one (larger z,
    // the viewer is on +z) may show.
    let mut snap = OwnedSnapshot::default();
    common::disc(&mut snap, [0.0, 0.0, 0.0], 1.0, 1, 0.05, 100.0, [0.0; 3], 0);
    let n = snap.position.len();
    common::disc(&mut snap, [0.0, 0.0, 0.0], 1.0, 1, 0.05, 140.0, [0.0; 3], 1);
    // The disc lies in the y-z plane: rotate both into the x-y plane, the second at z = 0.3.
    for (k, p) in snap.position.iter_mut().enumerate() {
        *p = [p[1], p[2], if k < n { 0.0 } else { 0.3 }];
    }
    let path = out_dir().join("painter.png");
    render_density_png(&path, &snap.view(), &options(View::Z)).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    let near = count_near(&img, viridis(1.0));
    let far = count_near(&img, viridis(0.0));
    assert!(near > 50_000, "near disc shows: {near}");
    assert!(far < near / 50, "far disc hidden: {far} vs {near}");

    // Viewed from the other side the order flips.
    let path = out_dir().join("painter_flipped.png");
    render_density_png(&path, &snap.view(), &options(View::Direction([0.0, 0.0, -1.0]))).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    let near = count_near(&img, viridis(0.0));
    let far = count_near(&img, viridis(1.0));
    assert!(near > 50_000 && far < near / 50, "flipped: near {near}, far {far}");
}

#[test]
fn views_parse() {
    assert_eq!("x".parse::<View>().unwrap(), View::X);
    assert_eq!("Z".parse::<View>().unwrap(), View::Z);
    assert_eq!("1,0,1".parse::<View>().unwrap(), View::Direction([1.0, 0.0, 1.0]));
    assert!("0,0,0".parse::<View>().is_err());
    assert!("up".parse::<View>().is_err());
    // Every basis is orthonormal and right-handed (right × up = towards viewer).
    for v in [View::X, View::Y, View::Z, View::Direction([1.0, 2.0, 3.0]), View::Direction([0.0, 0.0, -1.0])] {
        let (r, u, o) = v.basis();
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let cross = [r[1] * u[2] - r[2] * u[1], r[2] * u[0] - r[0] * u[2], r[0] * u[1] - r[1] * u[0]];
        assert!((dot(r, r) - 1.0).abs() < 1e-12 && (dot(u, u) - 1.0).abs() < 1e-12);
        assert!(dot(r, u).abs() < 1e-12);
        assert!((dot(cross, o) - 1.0).abs() < 1e-12, "{v:?}");
    }
}

#[test]
fn empty_snapshot_is_an_error_not_a_blank_picture() {
    let snap = OwnedSnapshot::default();
    let path = out_dir().join("empty.png");
    assert!(render_density_png(&path, &snap.view(), &ImageOptions::default()).is_err());
}

#[test]
fn energy_plot_renders_the_decay() {
    let e0 = 1.0e4;
    let mut ts = TimeSeries::new(e0, 0.0);
    ts.contact_time = Some(0.01);
    for k in 0..=400 {
        let t = k as f64 * 0.002;
        let e = if t < 0.01 { e0 } else { e0 * (0.002 + 0.998 * (-(t - 0.01) / 0.08).exp()) };
        ts.record(TimeSample {
            step: k,
            time: t,
            dt: 0.002,
            kinetic_energy: e,
            density_min: 100.0,
            density_max: 120.0,
            momentum: [0.0; 3],
            angular_momentum: [0.0; 3],
        });
    }
    let path = out_dir().join("energy.png");
    let opts = PlotOptions { title: "study-v20-b0: energy".into(), ..Default::default() };
    render_energy_png(&path, &ts, &opts).unwrap();
    let img = image::open(&path).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1000, 800));
    assert!(count_near(&img, [31, 119, 180]) > 500, "energy curve drawn");
    assert!(count_near(&img, [214, 39, 40]) > 500, "Q curve drawn");

    let short = TimeSeries::new(e0, 0.0);
    assert!(render_energy_png(&out_dir().join("short.png"), &short, &opts).is_err());
}

#[test]
fn a_few_escaped_particles_do_not_shrink_the_bodies() {
    let mut snap = common::two_discs(0.7);
    let framed = out_dir().join("discs_framed.png");
    render_density_png(&framed, &snap.view(), &options(View::Z)).unwrap();
    let before = count_near(&image::open(&framed).unwrap().to_rgb8(), viridis(1.0));
    // Two particles thrown 10 m away, as in a real head-on run.
    for x in [-10.0, 10.0] {
        snap.position.push([x, 0.3, 0.0]);
        snap.velocity.push([x, 0.0, 0.0]);
        snap.density.push(100.0);
        snap.porosity.push(0.9);
        snap.pressure.push(0.0);
        snap.stress_norm.push(0.0);
        snap.plastic_state.push(accrete_output::PlasticState::Elastic);
        snap.body.push(0);
        snap.id.push(snap.id.len() as u32);
    }
    let path = out_dir().join("discs_with_escapees.png");
    render_density_png(&path, &snap.view(), &options(View::Z)).unwrap();
    let after = count_near(&image::open(&path).unwrap().to_rgb8(), viridis(1.0));
    assert!(after as f64 > 0.8 * before as f64, "bodies keep their size: {after} vs {before} pixels");

    // With every particle framed, the bodies shrink.
    let all = ImageOptions { outlier_fraction: 0.0, ..options(View::Z) };
    render_density_png(&path, &snap.view(), &all).unwrap();
    let tiny = count_near(&image::open(&path).unwrap().to_rgb8(), viridis(1.0));
    assert!((tiny as f64) < 0.5 * before as f64, "{tiny} vs {before}");
}

/// Issue 19, item 7: the bar topped out at 0.207 while its note said the data reach
/// 0.246: a clipped end is now labelled with its value as "≥", and the note names its unit.
#[test]
fn a_clipped_colour_bar_says_where_it_clips() {
    let ticks = [0.10, 0.12, 0.14, 0.16, 0.18, 0.20];
    let (labels, note) = accrete_output::image::colour_bar_labels((100.0, 207.0), (100.0, 246.0), &ticks, 2);
    let texts: Vec<&str> = labels.iter().map(|(_, t)| t.as_str()).collect();
    assert_eq!(texts.last(), Some(&"≥ 0.207"), "{texts:?}");
    let (near_end, _) = accrete_output::image::colour_bar_labels((100.0, 207.0), (100.0, 246.0), &[0.15, 0.204], 3);
    assert!(!near_end.iter().any(|(v, _)| *v == 0.204), "a tick that would crowd the labelled end gives way");
    let (first, second) = note.expect("a note when clipped");
    assert!(first.contains("g/cm³") && second.contains("0.246"), "{first} {second}");
    let (labels, note) = accrete_output::image::colour_bar_labels((100.0, 250.0), (100.0, 246.0), &ticks, 2);
    assert!(note.is_none() && labels.len() == ticks.len(), "nothing clipped: plain ticks");
}
