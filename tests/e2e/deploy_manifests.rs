//! The container files against issue 19: workers on a read-only root file system have a
//! writable scratch directory, the database password is kept once, and the image's health
//! check holds for `accrete work` containers (which listen on nothing). Text checks: the
//! manifests are also rendered and validated by hand (deploy/README.md says how).

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn read(path: &str) -> String {
    std::fs::read_to_string(std::path::Path::new(ROOT).join(path)).unwrap()
}

#[test]
fn read_only_pods_that_draw_figures_have_a_writable_scratch_directory() {
    let worker = read("deploy/kubernetes/worker.yaml");
    assert!(worker.contains("readOnlyRootFilesystem: true"));
    assert!(worker.contains("mountPath: /tmp") && worker.contains("emptyDir:"), "an emptyDir on /tmp:\n{worker}");
    assert!(worker.contains("name: ACCRETE_SCRATCH_DIR\n              value: /tmp"), "{worker}");
    // The API pods compute nothing, so draw nothing.
    assert!(read("deploy/kubernetes/api.yaml").contains(r#"args: ["serve", "--workers", "0"]"#));
}

#[test]
fn the_database_password_is_kept_once() {
    let secret = read("deploy/kubernetes/secret.yaml");
    assert_eq!(secret.matches("change-me").count(), 2, "the token and the password, once each:\n{secret}");
    assert!(!secret.contains("postgres://"), "no second copy inside a URL:\n{secret}");
    for pod in ["deploy/kubernetes/api.yaml", "deploy/kubernetes/worker.yaml"] {
        let text = read(pod);
        assert!(text.contains("key: postgres-password") && text.contains("$(POSTGRES_PASSWORD)@"), "{pod}");
    }
}

#[test]
fn the_image_is_stripped_and_its_health_check_fits_work_containers() {
    let dockerfile = read("Dockerfile");
    assert!(dockerfile.contains("CARGO_PROFILE_RELEASE_STRIP=debuginfo"));
    let check = dockerfile.lines().skip_while(|l| !l.starts_with("HEALTHCHECK")).nth(1).unwrap();
    assert!(check.contains("/proc/1/cmdline") && check.contains("' work'") && check.contains("/healthz"), "{check}");
}
