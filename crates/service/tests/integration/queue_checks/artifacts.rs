//! Run artifacts in storage, on either backend: kept with the result the lease computed,
//! in the database or as file references, read back by result id; a stale attempt stores
//! none, and a run that reused the result reaches the same files.

use accrete_service::storage::*;

use super::{result, sweep};

fn png(name: &str, bytes: &[u8]) -> NewArtifact {
    NewArtifact {
        name: name.into(),
        content_type: "image/png".into(),
        content_encoding: None,
        body: ArtifactBody::Bytes(bytes.to_vec()),
    }
}

pub async fn artifacts_are_kept_per_result(s: &DynStore) {
    s.create_sweep(sweep(1, "art")).await.unwrap();
    let now = now_millis();
    let c = s.claim("n:1:0", now, now + 60_000).await.unwrap().unwrap();

    // Before the result exists nothing can be attached.
    assert_eq!(s.put_artifacts(c.lease(), &[png("early.png", b"x")], now).await.unwrap(), 0);
    assert!(s.complete(c.lease(), now, Completion::Computed(result(&c.scenario_hash))).await.unwrap());

    // Binary bytes round-trip exactly (every byte value), file references keep their path.
    let all_bytes: Vec<u8> = (0..=255u8).cycle().take(70_000).collect();
    let vtu = NewArtifact {
        name: "final.vtu".into(),
        content_type: "application/xml".into(),
        content_encoding: Some("gzip".into()),
        body: ArtifactBody::File { path: "ar/art0/final.vtu".into(), size: 1234 },
    };
    let stored = s.put_artifacts(c.lease(), &[png("final_density.png", &all_bytes), vtu], now).await.unwrap();
    assert_eq!(stored, 2);
    // A second write of the same names keeps the first.
    assert_eq!(s.put_artifacts(c.lease(), &[png("final_density.png", b"other")], now).await.unwrap(), 0);
    // A stale attempt (another attempt number) attaches nothing.
    let stale = Lease { run_id: c.run_id, attempt: c.attempt + 1 };
    assert_eq!(s.put_artifacts(stale, &[png("stale.png", b"x")], now).await.unwrap(), 0);

    let run = s.get_run(c.run_id).await.unwrap().unwrap();
    let result_id = run.result.as_ref().unwrap().id;
    let listed = s.list_artifacts(result_id).await.unwrap();
    let names: Vec<&str> = listed.iter().map(|a| a.name.as_str()).collect();
    assert_eq!(names, ["final_density.png", "final.vtu"]);
    assert_eq!(listed[0].size, 70_000);
    assert_eq!(listed[0].path, None);
    assert_eq!(listed[1].size, 1234);
    assert_eq!(listed[1].content_encoding.as_deref(), Some("gzip"));
    assert_eq!(listed[1].path.as_deref(), Some("ar/art0/final.vtu"));

    let got = s.get_artifact(result_id, "final_density.png").await.unwrap().unwrap();
    assert_eq!(got.data.as_deref(), Some(all_bytes.as_slice()));
    assert_eq!(got.info.content_type, "image/png");
    let file = s.get_artifact(result_id, "final.vtu").await.unwrap().unwrap();
    assert_eq!(file.data, None);
    assert!(s.get_artifact(result_id, "missing.png").await.unwrap().is_none());
    assert!(s.list_artifacts(result_id + 1000).await.unwrap().is_empty());

    // A later sweep with the same scenario reuses the result, and so reaches its files.
    let Created::New { sweep_id: second, reused: 1, .. } = s.create_sweep(sweep(1, "art")).await.unwrap() else {
        panic!("the second sweep reuses the result")
    };
    let all = s.list_runs(second, None, 10, None).await.unwrap();
    let reused = all[0].result.as_ref().expect("reused result");
    assert!(all[0].reused);
    assert_eq!(reused.id, result_id);
    assert_eq!(s.list_artifacts(reused.id).await.unwrap().len(), 2);
}
