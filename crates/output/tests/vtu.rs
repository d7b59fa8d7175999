//! The `.vtu` and `.pvd` files parse as XML and give back exactly the numbers written.

mod common;

use std::collections::HashMap;
use std::path::PathBuf;

use accrete_output::{vtu, Encoding, OwnedSnapshot, SnapshotSeries};
use base64::Engine as _;
use quick_xml::events::Event;
use quick_xml::Reader;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("accrete-output-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A parsed DataArray: its attributes and text.
struct Array {
    attrs: HashMap<String, String>,
    text: String,
}

/// Parse a VTK XML document with quick-xml; return the root attributes, the Piece
/// attributes and all DataArrays by Name (the Points array has no name: "Points").
fn parse(text: &str) -> (HashMap<String, String>, HashMap<String, String>, HashMap<String, Array>) {
    let mut reader = Reader::from_str(text);
    let mut root = HashMap::new();
    let mut piece = HashMap::new();
    let mut arrays = HashMap::new();
    let mut current: Option<Array> = None;
    let mut in_points = false;
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) => {
                let attrs: HashMap<String, String> = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        (String::from_utf8(a.key.as_ref().to_vec()).unwrap(), a.unescape_value().unwrap().into_owned())
                    })
                    .collect();
                match e.name().as_ref() {
                    b"VTKFile" => root = attrs,
                    b"Piece" => piece = attrs,
                    b"Points" => in_points = true,
                    b"DataArray" => current = Some(Array { attrs, text: String::new() }),
                    _ => {}
                }
            }
            Event::Text(t) => {
                if let Some(a) = current.as_mut() {
                    a.text.push_str(&t.unescape().unwrap());
                }
            }
            Event::End(e) => match e.name().as_ref() {
                b"Points" => in_points = false,
                b"DataArray" => {
                    let a = current.take().unwrap();
                    let name = a.attrs.get("Name").cloned().unwrap_or_else(|| {
                        assert!(in_points, "only the Points array may be unnamed");
                        "Points".to_string()
                    });
                    arrays.insert(name, a);
                }
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    (root, piece, arrays)
}

/// Decode a DataArray's values as f64 (ints widened), honouring its type and format.
fn values(a: &Array) -> Vec<f64> {
    let ty = a.attrs["type"].as_str();
    match a.attrs["format"].as_str() {
        "ascii" => a.text.split_whitespace().map(|w| w.parse::<f64>().unwrap()).collect(),
        "binary" => {
            let bytes = base64::engine::general_purpose::STANDARD.decode(a.text.trim()).unwrap();
            let declared = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
            let data = &bytes[8..];
            assert_eq!(declared, data.len(), "UInt64 header must give the byte count");
            match ty {
                "Float64" => data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect(),
                "Int64" => data.chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap()) as f64).collect(),
                "UInt32" => data.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap()) as f64).collect(),
                "UInt8" => data.iter().map(|&b| b as f64).collect(),
                other => panic!("unexpected type {other}"),
            }
        }
        other => panic!("unexpected format {other}"),
    }
}

fn check_round_trip(snap: &OwnedSnapshot, encoding: Encoding) {
    let text = vtu::vtu_string(&snap.view(), encoding).unwrap();
    let (root, piece, arrays) = parse(&text);
    assert_eq!(root["type"], "UnstructuredGrid");
    assert_eq!(root["byte_order"], "LittleEndian");
    assert_eq!(root["header_type"], "UInt64");
    let n = snap.position.len();
    assert_eq!(piece["NumberOfPoints"], n.to_string());
    assert_eq!(piece["NumberOfCells"], n.to_string());

    let flat = |v: &[[f64; 3]]| v.iter().flatten().copied().collect::<Vec<f64>>();
    assert_eq!(arrays["Points"].attrs["NumberOfComponents"], "3");
    assert_eq!(values(&arrays["Points"]), flat(&snap.position));
    assert_eq!(values(&arrays["velocity"]), flat(&snap.velocity));
    assert_eq!(values(&arrays["density"]), snap.density);
    assert_eq!(values(&arrays["porosity"]), snap.porosity);
    assert_eq!(values(&arrays["pressure"]), snap.pressure);
    assert_eq!(values(&arrays["deviatoric_stress_norm"]), snap.stress_norm);
    let states: Vec<f64> = snap.plastic_state.iter().map(|s| *s as u8 as f64).collect();
    assert_eq!(values(&arrays["plastic_state"]), states);
    assert_eq!(values(&arrays["body"]), snap.body.iter().map(|&b| b as f64).collect::<Vec<_>>());
    assert_eq!(values(&arrays["id"]), snap.id.iter().map(|&b| b as f64).collect::<Vec<_>>());
    // One vertex cell per point.
    assert_eq!(values(&arrays["connectivity"]), (0..n).map(|k| k as f64).collect::<Vec<_>>());
    assert_eq!(values(&arrays["offsets"]), (1..=n).map(|k| k as f64).collect::<Vec<_>>());
    assert!(values(&arrays["types"]).iter().all(|&t| t == 1.0));
    assert_eq!(values(&arrays["TimeValue"]), vec![snap.time]);
}

#[test]
fn binary_vtu_round_trips_every_field() {
    let mut snap = common::two_discs(0.123_456_789);
    common::jitter(&mut snap);
    // Values that a lossy formatter would spoil.
    snap.density[0] = 0.1 + 0.2;
    snap.pressure[1] = -1.0e-300;
    snap.stress_norm[2] = 6.02e23;
    check_round_trip(&snap, Encoding::Binary);
}

#[test]
fn ascii_vtu_round_trips_every_field() {
    let mut snap = common::two_discs(0.5);
    snap.density[0] = 0.1 + 0.2;
    snap.pressure[1] = -1.0e-300;
    check_round_trip(&snap, Encoding::Ascii);
}

#[test]
fn binary_is_smaller_than_ascii() {
    let mut snap = common::two_discs(0.0);
    common::jitter(&mut snap);
    let bin = vtu::vtu_string(&snap.view(), Encoding::Binary).unwrap();
    let ascii = vtu::vtu_string(&snap.view(), Encoding::Ascii).unwrap();
    assert!(bin.len() < ascii.len(), "binary {} vs ascii {}", bin.len(), ascii.len());
}

#[test]
fn mismatched_arrays_are_rejected() {
    let mut snap = common::two_discs(0.0);
    snap.density.pop();
    let err = vtu::vtu_string(&snap.view(), Encoding::Binary).unwrap_err();
    assert!(err.to_string().contains("density"), "{err}");
    let mut snap = common::two_discs(0.0);
    snap.position[3][1] = f64::NAN;
    assert!(vtu::vtu_string(&snap.view(), Encoding::Binary).is_err());
}

#[test]
fn series_writes_vtu_files_and_a_pvd_listing_them_with_times() {
    let dir = temp_dir("series");
    let mut series = SnapshotSeries::new(&dir, "snapshot", Encoding::Binary);
    let times = [0.0, 0.05, 0.1];
    for &t in &times {
        let path = series.write(&common::two_discs(t).view()).unwrap();
        assert!(path.exists());
    }
    let pvd = std::fs::read_to_string(series.pvd_path()).unwrap();
    let mut reader = Reader::from_str(&pvd);
    let mut sets = vec![];
    let mut root_type = String::new();
    loop {
        match reader.read_event().unwrap() {
            Event::Start(e) if e.name().as_ref() == b"VTKFile" => {
                root_type = e.try_get_attribute("type").unwrap().unwrap().unescape_value().unwrap().into_owned();
            }
            Event::Empty(e) if e.name().as_ref() == b"DataSet" => {
                let get = |k: &str| e.try_get_attribute(k).unwrap().unwrap().unescape_value().unwrap().into_owned();
                sets.push((get("timestep").parse::<f64>().unwrap(), get("file")));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(root_type, "Collection");
    assert_eq!(sets.len(), 3);
    for ((t, file), expected) in sets.iter().zip(times) {
        assert_eq!(*t, expected);
        let text = std::fs::read_to_string(dir.join(file)).unwrap();
        let (_, _, arrays) = parse(&text);
        assert_eq!(values(&arrays["TimeValue"]), vec![expected]);
    }
    assert_eq!(series.entries().len(), 3);
    // No temporary files are left behind.
    assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")));
    std::fs::remove_dir_all(&dir).unwrap();
}
