//! The container and deploy files (`docker/`, `deploy/`, the root `.dockerignore`), checked
//! without a Docker engine or a cluster, which these machines do not have: every YAML file
//! parses; every environment variable they set is an option of `mmplan serve` (the ground truth
//! is the binary's own `serve --help`); the real binary starts with each file's environment and
//! answers every probe path with 200, and the image's health-check script passes against it;
//! ports agree; the image runs as a non-root user with the data directory as a volume; every
//! image is pinned by tag.

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};

/// Variables the deploy files set although `mmplan serve` does not read them yet, with what
/// will make them honoured. Nothing else may be set that `mmplan serve --help` does not list.
const NOT_YET_HONOURED: &[(&str, &str)] = &[];

/// Least `terminationGracePeriodSeconds`: the service exits well within 25 s of SIGTERM.
const MIN_GRACE_S: u64 = 30;
/// Time the process needs after the drain to re-queue jobs, close the database and exit.
const EXIT_MARGIN_S: u64 = 10;

#[path = "deploy_manifests/compose.rs"]
mod compose;
#[path = "deploy_manifests/dockerfile.rs"]
mod dockerfile;
#[path = "deploy_manifests/kubernetes.rs"]
mod kubernetes;
#[path = "deploy_manifests/postgres.rs"]
mod postgres;
#[path = "deploy_manifests/serving.rs"]
mod serving;
#[path = "deploy_manifests/support.rs"]
mod support;
use crate::common::test_db;

use compose::*;
use dockerfile::*;
use kubernetes::*;
use postgres::*;
use serving::*;
use support::*;

// ---------------------------------------------------------------------------------------------
// Every environment a deploy file gives the container
// ---------------------------------------------------------------------------------------------

/// (where, environment, probe paths) for the image alone, each Kubernetes variant and each
/// compose service that runs mmplan.
fn deploy_environments() -> Vec<(String, BTreeMap<String, String>, Vec<String>)> {
    let mut all = vec![(
        "docker/Dockerfile".to_owned(),
        dockerfile_env(),
        vec!["/livez".to_owned()],
    )];
    for variant in variants() {
        let paths = variant.probes().into_iter().map(|(_, p, _)| p).collect();
        all.push((
            format!("deploy/kubernetes/{}", variant.name),
            variant.env(),
            paths,
        ));
    }
    let compose = compose();
    for (name, service) in compose_mmplan_services(&compose) {
        let env = compose_env(&service, &name);
        all.push((
            format!("deploy/docker-compose.yml services.{name}"),
            env,
            vec!["/livez".to_owned()],
        ));
    }
    all
}

/// `env` as the test runs it: the listen address moved to a free loopback port, with access
/// control on (`MMPLAN_AUTH=required`) when the file's address is not loopback and it leaves
/// the mode to `auto`, as it would be in the container. The image alone sets no token; it gets
/// one, as `docker run -e MMPLAN_TOKENS=…` in docs/deploy.md.
fn on_loopback(place: &str, mut env: BTreeMap<String, String>) -> BTreeMap<String, String> {
    let (host, _) = split_address(&env["MMPLAN_LISTEN"]);
    assert_eq!(
        host, "0.0.0.0",
        "{place}: a container must listen on every interface"
    );
    let loopback = host.parse::<std::net::IpAddr>().unwrap().is_loopback();
    let auto = env.get("MMPLAN_AUTH").is_none_or(|m| m == "auto");
    if !loopback && auto {
        env.insert("MMPLAN_AUTH".into(), "required".into());
    }
    let has_tokens = env.contains_key("MMPLAN_TOKENS") || env.contains_key("MMPLAN_TOKENS_FILE");
    if !has_tokens {
        assert_eq!(
            place, "docker/Dockerfile",
            "{place}: no access token configured"
        );
        let digest = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
        env.insert("MMPLAN_TOKENS".into(), format!("me:admin:{digest}"));
    }
    env.insert(
        "MMPLAN_LISTEN".into(),
        format!("127.0.0.1:{}", free_loopback_port()),
    );
    env
}

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------

#[test]
fn every_yaml_file_under_deploy_parses_and_every_kubernetes_document_has_a_kind() {
    let mut files = Vec::new();
    yaml_files(&root().join("deploy"), &mut files);
    assert!(files.len() >= 12, "{files:?}");
    for file in &files {
        let documents = yaml_documents(file);
        assert!(!documents.is_empty(), "{}: no document", file.display());
        if file.starts_with(root().join("deploy/kubernetes")) {
            for document in &documents {
                assert!(
                    document["apiVersion"].is_string() && document["kind"].is_string(),
                    "{}: a document without apiVersion and kind",
                    file.display()
                );
            }
        }
    }
}

#[test]
fn every_variable_the_deploy_files_set_is_an_option_of_mmplan_serve() {
    let honoured = honoured_variables();
    let pending: BTreeSet<&str> = NOT_YET_HONOURED.iter().map(|(n, _)| *n).collect();
    let mut set_anywhere = BTreeSet::new();
    for (place, env, _) in deploy_environments() {
        for name in env.keys() {
            assert!(
                honoured.contains(name) || pending.contains(name.as_str()),
                "{place} sets {name}, which `mmplan serve` does not read (it reads {honoured:?})"
            );
            set_anywhere.insert(name.clone());
        }
    }
    for (name, _) in NOT_YET_HONOURED {
        assert!(
            set_anywhere.contains(*name),
            "{name} is in NOT_YET_HONOURED but no deploy file sets it: remove it"
        );
    }
}

#[test]
fn the_not_yet_honoured_variables_are_still_not_read_and_say_so_in_the_docs() {
    let honoured = honoured_variables();
    let docs = read("docs/deploy.md");
    for (name, why) in NOT_YET_HONOURED {
        assert!(
            !honoured.contains(*name),
            "`mmplan serve` reads {name} now ({why}): remove it from NOT_YET_HONOURED, the \
             'not yet honoured' notes in deploy/ and docs/deploy.md"
        );
        let noted = docs
            .lines()
            .any(|l| l.contains(name) && l.to_lowercase().contains("not yet honoured"));
        assert!(
            noted,
            "docs/deploy.md must say that {name} is not yet honoured"
        );
    }
}

#[test]
fn every_configmap_and_secret_is_consumed_by_the_deployment_so_its_keys_are_checked() {
    for variant in variants() {
        let (_, used) = variant.container_env();
        for kind in ["ConfigMap", "Secret"] {
            for object in variant.of_kind(kind) {
                let name = text(&object["metadata"]["name"], kind).to_owned();
                assert!(
                    used.contains(&(kind.to_owned(), name.clone())),
                    "{}: {kind} {name} is not used by the Deployment",
                    variant.name
                );
            }
        }
    }
}

#[test]
fn probes_are_the_health_endpoints_of_the_router() {
    let routes = mmplan::http::route_table();
    for variant in variants() {
        let probes = variant.probes();
        let path_of = |kind: &str| {
            probes
                .iter()
                .find(|(k, _, _)| *k == kind)
                .map(|(_, p, _)| p.as_str())
                .unwrap_or_else(|| panic!("{}: no {kind}", variant.name))
        };
        // Readiness must be /readyz: it fails while the service drains, liveness does not.
        assert_eq!(path_of("livenessProbe"), "/livez", "{}", variant.name);
        assert_eq!(path_of("readinessProbe"), "/readyz", "{}", variant.name);
        for (kind, path, _) in &probes {
            assert!(
                routes.iter().any(|(m, p)| *m == "GET" && p == path),
                "{}: {kind} path {path} is not a GET route",
                variant.name
            );
        }
    }
    let script = read("docker/healthcheck.sh");
    assert!(
        script.contains("GET /livez "),
        "the health check probes /livez"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_binary_starts_with_each_deploy_environment_and_answers_every_probe_with_200() {
    let client = reqwest::Client::new();
    for (place, env, probe_paths) in deploy_environments() {
        let dir = tempfile::tempdir().unwrap();
        // Only the address and the database are swapped for loopback and a throw-away
        // database; every other variable is the deploy file's own. A `postgres://` URL keeps
        // its scheme, password and query and gets a fresh database on the local server, owned
        // by a fresh role that is no superuser (what docs/deploy.md asks of the server).
        let mut env = on_loopback(&place, env);
        let listen = env["MMPLAN_LISTEN"].clone();
        let file_url = env["DATABASE_URL"].clone();
        let sqlite_file = dir.path().join("mmplan.db");
        let pg_database = if is_postgres(&file_url) {
            let database = deploy_database(&file_url).await;
            env.insert("DATABASE_URL".into(), database.url.clone());
            Some(database)
        } else {
            assert!(file_url.starts_with("sqlite:"), "{place}: {file_url}");
            env.insert(
                "DATABASE_URL".into(),
                format!("sqlite://{}", sqlite_file.display()),
            );
            None
        };
        let served = serve(&place, &env, dir.path()).await;
        for path in &probe_paths {
            let url = format!("http://{}{path}", served.address);
            let status = client.get(&url).send().await.unwrap().status();
            assert_eq!(status, 200, "{place}: GET {path}");
        }
        let status = client
            .get(format!("http://{}/v1/jobs", served.address))
            .send()
            .await
            .unwrap()
            .status();
        assert_eq!(status, 401, "{place}: the API needs a token");
        assert!(
            healthcheck(&listen).success(),
            "{place}: the health check fails"
        );
        let wildcard = listen.replace("127.0.0.1", "0.0.0.0");
        assert!(
            healthcheck(&wildcard).success(),
            "{place}: 0.0.0.0 is probed on loopback"
        );
        match &pg_database {
            Some(database) => {
                let (versions, owner) = migrated(&database.url).await;
                assert_eq!(
                    versions,
                    postgres_migration_versions(),
                    "{place}: migrations"
                );
                assert_eq!(owner, database.role, "{place}: the role created the tables");
            }
            None => assert!(
                sqlite_file.exists(),
                "{place}: the database was not created"
            ),
        }
        drop(served);
        assert!(
            !healthcheck(&listen).success(),
            "{place}: healthy without a server"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_multi_replica_variants_replicas_start_together_on_one_fresh_postgres_database() {
    let variant = variant("multi-replica-postgres");
    let replicas = variant.deployment()["spec"]["replicas"].as_u64().unwrap();
    let file_env = variant.env();
    let database = deploy_database(&file_env["DATABASE_URL"]).await;
    let dirs: Vec<_> = (0..replicas)
        .map(|_| tempfile::tempdir().unwrap())
        .collect();
    let envs: Vec<_> = dirs
        .iter()
        .map(|_| {
            let mut env = on_loopback(&variant.name, file_env.clone());
            env.insert("DATABASE_URL".into(), database.url.clone());
            env
        })
        .collect();
    // All at once: the migrations run under the migrator's advisory lock, once.
    let served = futures_util::future::join_all(
        envs.iter()
            .zip(&dirs)
            .map(|(env, dir)| serve(&variant.name, env, dir.path())),
    )
    .await;
    let client = reqwest::Client::new();
    for replica in &served {
        let url = format!("http://{}/readyz", replica.address);
        let status = client.get(&url).send().await.unwrap().status();
        assert_eq!(status, 200, "{}: replica {}", variant.name, replica.address);
    }
    let (versions, owner) = migrated(&database.url).await;
    assert_eq!(versions, postgres_migration_versions());
    assert_eq!(owner, database.role);
    drop(served);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_sslmode_require_the_binary_talks_to_postgres_over_tls() {
    // The local server has ssl on (a self-signed certificate): `require` encrypts without
    // verifying the certificate; verify-ca / verify-full need the server's CA in the trust store.
    let variant = variant("multi-replica-postgres");
    let mut env = on_loopback(&variant.name, variant.env());
    let database = deploy_database(&env["DATABASE_URL"]).await;
    let url = database.url.split('?').next().unwrap().to_owned() + "?sslmode=require";
    env.insert("DATABASE_URL".into(), url);
    let dir = tempfile::tempdir().unwrap();
    let served = serve(&variant.name, &env, dir.path()).await;
    let status = reqwest::get(format!("http://{}/readyz", served.address))
        .await
        .unwrap()
        .status();
    assert_eq!(status, 200);
    let admin = sqlx::PgPool::connect(&test_db::admin_url()).await.unwrap();
    let encrypted: Vec<bool> = sqlx::query_scalar(
        "SELECT s.ssl FROM pg_stat_ssl s JOIN pg_stat_activity a ON a.pid = s.pid \
         WHERE a.application_name = 'mmplan' AND a.datname = $1",
    )
    .bind(
        database
            .url
            .split('?')
            .next()
            .unwrap()
            .rsplit('/')
            .next()
            .unwrap(),
    )
    .fetch_all(&admin)
    .await
    .unwrap();
    assert!(!encrypted.is_empty(), "the service holds connections");
    assert!(
        encrypted.iter().all(|&e| e),
        "every connection is TLS: {encrypted:?}"
    );
    drop(served);
}

#[test]
fn ports_agree_across_the_dockerfile_the_manifests_and_compose() {
    let image_env = dockerfile_env();
    let (_, image_port) = split_address(&image_env["MMPLAN_LISTEN"]);
    let stage = runtime_stage();
    let exposed: Vec<&str> = all_args(&stage, "EXPOSE");
    assert_eq!(
        exposed,
        [image_port.to_string()],
        "EXPOSE and MMPLAN_LISTEN"
    );
    for variant in variants() {
        let (_, listen_port) = split_address(&variant.env()["MMPLAN_LISTEN"]);
        let http = variant.container_port(&Value::String("http".into()));
        assert_eq!(
            http,
            u64::from(listen_port),
            "{}: containerPort",
            variant.name
        );
        assert_eq!(http, u64::from(image_port), "{}: EXPOSE", variant.name);
        for (kind, path, port) in variant.probes() {
            assert_eq!(port, http, "{}: {kind} {path}", variant.name);
        }
        for service in variant.of_kind("Service") {
            for port in service["spec"]["ports"].as_array().unwrap() {
                let target = port.get("targetPort").unwrap_or(&port["port"]);
                assert_eq!(
                    variant.container_port(target),
                    http,
                    "{}: Service",
                    variant.name
                );
            }
        }
    }
    let compose = compose();
    for (name, service) in compose_mmplan_services(&compose) {
        let (_, listen_port) = split_address(&compose_env(&service, &name)["MMPLAN_LISTEN"]);
        let ports = service["ports"].as_array().expect("published ports");
        for mapping in ports {
            let mapping = text(mapping, &name);
            let container = mapping.rsplit(':').next().unwrap();
            assert_eq!(container, listen_port.to_string(), "{name}: {mapping}");
            assert!(
                mapping.starts_with("127.0.0.1:"),
                "{name}: publish on loopback only"
            );
        }
    }
}

#[test]
fn the_image_runs_as_a_non_root_user_with_the_data_directory_as_a_volume_and_a_health_check() {
    let stage = runtime_stage();
    let uid = dockerfile_uid();
    assert_ne!(uid, 0, "USER must not be root");
    let creates_user = all_args(&stage, "RUN")
        .iter()
        .any(|run| run.contains("useradd") && run.contains(&format!("--uid {uid}")));
    assert!(
        creates_user,
        "the runtime stage creates the user with uid {uid}"
    );

    let env = dockerfile_env();
    let data_dir = sqlite_directory(&env["DATABASE_URL"]).expect("DATABASE_URL is sqlite");
    let volumes: Vec<String> = all_args(&stage, "VOLUME")
        .iter()
        .flat_map(|v| exec_form(v))
        .collect();
    assert!(
        volumes.contains(&data_dir.display().to_string()),
        "VOLUME {volumes:?} does not hold the database directory {}",
        data_dir.display()
    );

    let healthcheck = all_args(&stage, "HEALTHCHECK");
    assert_eq!(healthcheck.len(), 1, "one HEALTHCHECK");
    let command = healthcheck[0]
        .split_once("CMD")
        .expect("HEALTHCHECK … CMD …")
        .1
        .trim();
    let command = exec_form(command);
    let copied = all_args(&stage, "COPY")
        .iter()
        .any(|c| *c == format!("docker/healthcheck.sh {}", command[0]));
    assert!(
        copied,
        "the health check {} is docker/healthcheck.sh",
        command[0]
    );
    assert!(
        healthcheck[0].contains("--timeout="),
        "the health check has a timeout"
    );

    assert_eq!(exec_form(all_args(&stage, "ENTRYPOINT")[0]), ["mmplan"]);
    assert_eq!(exec_form(all_args(&stage, "CMD")[0]), ["serve"]);
    let binary_copied = all_args(&stage, "COPY")
        .iter()
        .any(|c| c.starts_with("--from=builder ") && c.ends_with(" /usr/local/bin/mmplan"));
    assert!(
        binary_copied,
        "the runtime stage takes mmplan from the builder"
    );

    for variant in variants() {
        let security = &variant.pod()["securityContext"];
        assert_eq!(security["runAsNonRoot"], true, "{}", variant.name);
        assert_eq!(security["runAsUser"], uid, "{}: runAsUser", variant.name);
    }
}

/// `image` is `name:tag` or `name@sha256:…`, with a tag that is not `latest`.
fn assert_pinned(image: &str, place: &str) {
    if image.contains("@sha256:") {
        return;
    }
    let last = image.rsplit('/').next().unwrap();
    let tag = last.split_once(':').map(|(_, t)| t);
    assert!(
        matches!(tag, Some(t) if !t.is_empty() && t != "latest"),
        "{place}: image {image} is not pinned by tag"
    );
}

#[test]
fn every_image_is_pinned_by_tag_and_the_mmplan_image_by_the_crate_version() {
    let stages = dockerfile_stages();
    let mut stage_names = BTreeSet::new();
    let mut bases = Vec::new();
    for stage in &stages {
        let args: Vec<&str> = stage[0].args.split_whitespace().collect();
        let image = args.iter().find(|a| !a.starts_with("--")).unwrap();
        if !stage_names.contains(*image) {
            assert_pinned(image, "docker/Dockerfile FROM");
            bases.push(image.to_string());
        }
        if let Some(i) = args.iter().position(|a| a.eq_ignore_ascii_case("AS")) {
            stage_names.insert(args[i + 1].to_owned());
        }
    }
    // The binary links glibc dynamically: build and run on the same Debian release.
    let release = |image: &str| -> String {
        let tag = image.split_once(':').unwrap().1;
        let codename = tag
            .split('-')
            .find(|part| part.chars().all(|c| c.is_ascii_lowercase()) && *part != "slim");
        codename
            .unwrap_or_else(|| panic!("{image}: no Debian release in the tag"))
            .to_owned()
    };
    assert_eq!(bases.len(), 2, "{bases:?}");
    assert_eq!(release(&bases[0]), release(&bases[1]), "{bases:?}");
    // The builder's toolchain is at least the crate's rust-version.
    let toolchain = bases[0]
        .strip_prefix("rust:")
        .expect("the builder is rust:");
    let toolchain = toolchain.split('-').next().unwrap();
    let manifest = read("Cargo.toml");
    let required = manifest
        .lines()
        .find_map(|l| l.strip_prefix("rust-version = "))
        .map(|v| v.trim_matches('"').to_owned())
        .expect("rust-version in Cargo.toml");
    let parse = |v: &str| -> Vec<u32> { v.split('.').map(|p| p.parse().unwrap()).collect() };
    assert!(
        parse(toolchain) >= parse(&required),
        "rust:{toolchain} < {required}"
    );

    let mmplan_image = format!("mmplan:{}", version());
    for variant in variants() {
        let image = text(&variant.container()["image"], "image");
        assert_eq!(image, mmplan_image, "{}", variant.name);
        let kustomization = yaml_documents(&variant.dir.join("kustomization.yaml")).remove(0);
        for override_ in kustomization["images"].as_array().into_iter().flatten() {
            if let Some(tag) = override_.get("newTag") {
                assert_eq!(text(tag, "newTag"), version(), "{}: newTag", variant.name);
            }
        }
    }
    let compose = compose();
    for (name, service) in compose["services"].as_object().unwrap() {
        let image = text(&service["image"], name);
        assert_pinned(image, &format!("deploy/docker-compose.yml services.{name}"));
        if service.get("build").is_some() {
            assert_eq!(image, mmplan_image, "{name}");
        }
    }
}

#[test]
fn the_dockerfile_copies_what_the_build_needs_and_the_context_keeps_it() {
    let patterns: Vec<String> = read(".dockerignore")
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(str::to_owned)
        .collect();
    assert!(
        patterns.iter().all(|p| !p.starts_with('!')),
        "extend ignored() for exceptions"
    );
    for heavy in ["target", ".git", "mmplan.db", "data/x.db-wal"] {
        assert!(ignored(heavy, &patterns), "{heavy} is in the build context");
    }
    let mut copied = BTreeSet::new();
    for stage in dockerfile_stages() {
        for copy in all_args(&stage, "COPY") {
            if copy.starts_with("--from=") {
                continue;
            }
            let parts: Vec<&str> = copy.split_whitespace().collect();
            for source in &parts[..parts.len() - 1] {
                assert!(root().join(source).exists(), "COPY {source}: no such file");
                assert!(
                    !ignored(source, &patterns),
                    "COPY {source}: .dockerignore drops it"
                );
                copied.insert(source.trim_end_matches('/').to_owned());
            }
        }
    }
    for needed in ["Cargo.toml", "Cargo.lock", "src", "migrations", "benches"] {
        assert!(
            copied.contains(needed),
            "the Dockerfile does not copy {needed}"
        );
    }
    assert!(
        !root().join("build.rs").exists(),
        "a build script appeared: COPY it in docker/Dockerfile"
    );
    // The dependency layer's stub targets: one per [[bench]] of Cargo.toml, at its `path`
    // (default `benches/NAME.rs`).
    let manifest = read("Cargo.toml");
    let dockerfile = read("docker/Dockerfile");
    for bench in manifest.split("[[bench]]").skip(1) {
        let table: Vec<&str> = bench
            .lines()
            .skip(1)
            .take_while(|l| !l.starts_with('['))
            .collect();
        let value = |key: &str| {
            table
                .iter()
                .find_map(|l| l.strip_prefix(key)?.strip_prefix(" = "))
                .map(|v| v.trim_matches('"').to_owned())
        };
        let name = value("name").expect("a [[bench]] has a name");
        let path = value("path").unwrap_or_else(|| format!("benches/{name}.rs"));
        assert!(
            dockerfile.contains(&format!("> {path}")),
            "the dependency layer lacks the stub {path}"
        );
        assert!(root().join(&path).exists(), "{path}");
    }
    let build = "cargo build --release --locked";
    assert_eq!(
        dockerfile.matches(build).count(),
        2,
        "{build}: stub and real build"
    );
}

#[test]
fn both_kubernetes_variants_are_complete_and_hardened() {
    for variant in variants() {
        let name = &variant.name;
        // The kustomization lists exactly the other files of the directory.
        let kustomization = yaml_documents(&variant.dir.join("kustomization.yaml")).remove(0);
        let listed: BTreeSet<String> = kustomization["resources"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| text(r, "resources").to_owned())
            .collect();
        let mut files = Vec::new();
        yaml_files(&variant.dir, &mut files);
        let present: BTreeSet<String> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
            .filter(|f| f != "kustomization.yaml")
            .collect();
        assert_eq!(listed, present, "{name}: kustomization resources");

        let deployment = variant.deployment();
        let labels = variant.pod_labels();
        assert!(is_subset(
            &deployment["spec"]["selector"]["matchLabels"],
            labels
        ));
        for service in variant.of_kind("Service") {
            assert!(
                is_subset(&service["spec"]["selector"], labels),
                "{name}: Service"
            );
        }
        let grace = variant.grace_s();
        assert!(
            grace >= MIN_GRACE_S,
            "{name}: terminationGracePeriodSeconds {grace}"
        );
        // The preStop sleep runs first, then SIGTERM starts the drain: all within the grace.
        let pre_stop = variant.pre_stop_s();
        assert!(
            (1..=15).contains(&pre_stop),
            "{name}: a preStop sleep of 1-15 s lets the endpoints drop the pod first"
        );
        assert!(
            grace >= pre_stop + drain_s(&variant.env()) + EXIT_MARGIN_S,
            "{name}: terminationGracePeriodSeconds {grace} vs preStop {pre_stop} s + MMPLAN_DRAIN_SECONDS"
        );
        let container = variant.container();
        let security = &container["securityContext"];
        assert_eq!(security["readOnlyRootFilesystem"], true, "{name}");
        assert_eq!(security["allowPrivilegeEscalation"], false, "{name}");
        for field in ["requests", "limits"] {
            let resources = &container["resources"][field];
            let set = resources["cpu"].is_string() && resources["memory"].is_string();
            assert!(set, "{name}: resources.{field}");
        }
        let volumes = variant.volumes();
        for mount in variant.mounts().values() {
            let volume = text(&mount["name"], "volumeMounts[].name");
            assert!(
                volumes.contains_key(volume),
                "{name}: mount of undeclared {volume}"
            );
        }
        assert!(
            variant.mounts().contains_key("/tmp"),
            "{name}: SQLite needs a writable /tmp"
        );
    }
}

#[test]
fn the_single_replica_variant_keeps_sqlite_on_one_writable_persistent_volume() {
    let variant = variant("single-replica");
    let spec = &variant.deployment()["spec"];
    assert_eq!(spec["replicas"], 1, "SQLite has one writer");
    assert_eq!(spec["strategy"]["type"], "Recreate");
    let data_dir = sqlite_directory(&variant.env()["DATABASE_URL"]).expect("a sqlite URL");
    let mounts = variant.mounts();
    let mount = mounts
        .get(data_dir.to_str().unwrap())
        .unwrap_or_else(|| panic!("nothing mounted at {}", data_dir.display()));
    assert_ne!(mount["readOnly"], true, "the data volume is writable");
    let volume = &variant.volumes()[text(&mount["name"], "name")];
    let claim = text(&volume["persistentVolumeClaim"]["claimName"], "claimName");
    let pvc = variant.named("PersistentVolumeClaim", claim);
    assert_eq!(pvc["spec"]["accessModes"][0], "ReadWriteOnce");
    assert_eq!(
        variant.pod()["securityContext"]["fsGroup"],
        dockerfile_uid()
    );
}

#[test]
fn the_multi_replica_variant_takes_postgres_from_a_secret_and_has_a_disruption_budget() {
    let variant = variant("multi-replica-postgres");
    let replicas = variant.deployment()["spec"]["replicas"].as_u64().unwrap();
    assert!(replicas >= 2, "replicas {replicas}");
    assert!(variant.of_kind("PersistentVolumeClaim").is_empty(), "a PVC");
    let persistent = |v: &&Value| v.get("persistentVolumeClaim").is_some();
    assert!(!variant.volumes().values().any(persistent), "a PVC volume");
    let database_url = &variant.env()["DATABASE_URL"];
    assert!(database_url.starts_with("postgres://"), "{database_url}");
    // How long a dead replica's jobs wait is a decision of the deployment, not a default.
    let config_keys: BTreeSet<String> = variant
        .of_kind("ConfigMap")
        .iter()
        .flat_map(|c| string_map(&c["data"], "data").into_keys())
        .collect();
    assert!(
        config_keys.contains("MMPLAN_LEASE_SECONDS"),
        "MMPLAN_LEASE_SECONDS set explicitly"
    );
    let env = variant.container()["env"].as_array().unwrap();
    let from_secret = env
        .iter()
        .any(|e| e["name"] == "DATABASE_URL" && e["valueFrom"]["secretKeyRef"].is_object());
    assert!(from_secret, "DATABASE_URL comes from a Secret");
    let budgets = variant.of_kind("PodDisruptionBudget");
    assert_eq!(budgets.len(), 1, "one PodDisruptionBudget");
    let budget = &budgets[0]["spec"];
    assert!(is_subset(
        &budget["selector"]["matchLabels"],
        variant.pod_labels()
    ));
    let min_available = budget["minAvailable"].as_u64().unwrap();
    assert!(min_available < replicas, "drains would be blocked");
}

#[test]
fn compose_runs_mmplan_on_a_healthy_postgres_and_has_a_sqlite_profile() {
    let compose = compose();
    let services = compose["services"].as_object().unwrap();
    let named_volumes = compose["volumes"].as_object().expect("named volumes");
    let postgres = &services["postgres"];
    assert!(text(&postgres["image"], "postgres").starts_with("postgres:16"));
    assert!(
        postgres["healthcheck"]["test"].is_array(),
        "postgres has a healthcheck"
    );
    let postgres_volume = text(&postgres["volumes"][0], "volume");
    assert!(named_volumes.contains_key(postgres_volume.split(':').next().unwrap()));

    let mut sqlite_profile = false;
    for (name, service) in compose_mmplan_services(&compose) {
        assert_eq!(
            service["build"]["context"], "..",
            "{name}: context is the repository root"
        );
        let env = compose_env(&service, &name);
        let grace = seconds(text(&service["stop_grace_period"], &name));
        assert!(
            grace >= drain_s(&env) + EXIT_MARGIN_S,
            "{name}: stop_grace_period"
        );
        let url = &env["DATABASE_URL"];
        if url.starts_with("postgres://") {
            assert_eq!(
                service["depends_on"]["postgres"]["condition"],
                "service_healthy"
            );
            assert!(url.contains("@postgres:5432/"), "{name}: {url}");
            assert!(
                service.get("profiles").is_none(),
                "{name}: the default setup"
            );
        } else {
            let data_dir = sqlite_directory(url).expect("sqlite or postgres");
            let profiles = service["profiles"].as_array().expect("a profile");
            assert!(
                profiles.contains(&Value::from("sqlite")),
                "{name}: profile sqlite"
            );
            let mount = format!(":{}", data_dir.display());
            let volume = service["volumes"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| text(v, "volume"))
                .find(|v| v.ends_with(&mount))
                .unwrap_or_else(|| panic!("{name}: no volume at {}", data_dir.display()));
            assert!(named_volumes.contains_key(volume.split(':').next().unwrap()));
            sqlite_profile = true;
        }
    }
    assert!(
        sqlite_profile,
        "a compose profile runs the SQLite single node"
    );
}
