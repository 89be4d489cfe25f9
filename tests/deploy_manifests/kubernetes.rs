//! The kustomizations under `deploy/kubernetes/`.

use super::support::*;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

/// One directory of `deploy/kubernetes/` with its kustomization.
pub struct Variant {
    pub name: String,
    pub dir: PathBuf,
    pub objects: Vec<Value>,
}

pub fn variants() -> Vec<Variant> {
    let base = root().join("deploy/kubernetes");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&base)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    let found: Vec<Variant> = dirs
        .into_iter()
        .map(|dir| {
            let mut files = Vec::new();
            yaml_files(&dir, &mut files);
            let objects = files
                .iter()
                .filter(|f| !f.ends_with("kustomization.yaml"))
                .flat_map(|f| yaml_documents(f))
                .collect();
            Variant {
                name: dir.file_name().unwrap().to_string_lossy().into_owned(),
                dir,
                objects,
            }
        })
        .collect();
    let names: Vec<&str> = found.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["multi-replica-postgres", "single-replica"]);
    found
}

/// The variant in `deploy/kubernetes/<name>`.
pub fn variant(name: &str) -> Variant {
    variants()
        .into_iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variant {name}"))
}

impl Variant {
    pub fn of_kind(&self, kind: &str) -> Vec<&Value> {
        self.objects.iter().filter(|o| o["kind"] == kind).collect()
    }

    pub fn named(&self, kind: &str, name: &str) -> &Value {
        self.of_kind(kind)
            .into_iter()
            .find(|o| o["metadata"]["name"] == name)
            .unwrap_or_else(|| panic!("{}: no {kind} named {name}", self.name))
    }

    pub fn deployment(&self) -> &Value {
        let deployments = self.of_kind("Deployment");
        assert_eq!(deployments.len(), 1, "{}: one Deployment", self.name);
        deployments[0]
    }

    pub fn pod(&self) -> &Value {
        &self.deployment()["spec"]["template"]["spec"]
    }

    pub fn container(&self) -> &Value {
        let containers = self.pod()["containers"].as_array().unwrap();
        assert_eq!(containers.len(), 1, "{}: one container", self.name);
        &containers[0]
    }

    /// Keys and values of a ConfigMap or Secret (`stringData`; `data` would be base64).
    pub fn values(&self, kind: &str, name: &str) -> BTreeMap<String, String> {
        let object = self.named(kind, name);
        assert!(
            object.get("data").is_none() || kind == "ConfigMap",
            "{}: write Secret {name} as stringData",
            self.name
        );
        let field = if kind == "Secret" {
            "stringData"
        } else {
            "data"
        };
        string_map(&object[field], &format!("{}/{kind}/{name}", self.name))
    }

    /// The environment of the container, with where each ConfigMap and Secret is used.
    pub fn container_env(&self) -> (BTreeMap<String, String>, BTreeSet<(String, String)>) {
        let container = self.container();
        let mut env = BTreeMap::new();
        let mut used = BTreeSet::new();
        for source in container["envFrom"].as_array().into_iter().flatten() {
            for (field, kind) in [("configMapRef", "ConfigMap"), ("secretRef", "Secret")] {
                if let Some(reference) = source.get(field) {
                    let name = text(&reference["name"], field);
                    env.extend(self.values(kind, name));
                    used.insert((kind.to_owned(), name.to_owned()));
                }
            }
        }
        for entry in container["env"].as_array().into_iter().flatten() {
            let name = text(&entry["name"], "env[].name").to_owned();
            let value = if let Some(v) = entry.get("value") {
                text(v, &name).to_owned()
            } else {
                let from = &entry["valueFrom"];
                let (kind, reference) =
                    match (from.get("secretKeyRef"), from.get("configMapKeyRef")) {
                        (Some(r), None) => ("Secret", r),
                        (None, Some(r)) => ("ConfigMap", r),
                        _ => panic!("{}: env {name} needs a value or a key reference", self.name),
                    };
                let source = text(&reference["name"], &name);
                let key = text(&reference["key"], &name);
                used.insert((kind.to_owned(), source.to_owned()));
                self.values(kind, source)
                    .remove(key)
                    .unwrap_or_else(|| panic!("{}: {kind} {source} has no key {key}", self.name))
            };
            env.insert(name, value);
        }
        (env, used)
    }

    pub fn env(&self) -> BTreeMap<String, String> {
        self.container_env().0
    }

    /// The container port a Service or probe `port` (name or number) resolves to.
    pub fn container_port(&self, port: &Value) -> u64 {
        let ports = self.container()["ports"].as_array().unwrap();
        let found = match port {
            Value::String(name) => ports.iter().find(|p| p["name"] == name.as_str()),
            Value::Number(n) => ports
                .iter()
                .find(|p| p["containerPort"].as_u64() == n.as_u64()),
            other => panic!("{}: bad port {other}", self.name),
        };
        found
            .unwrap_or_else(|| panic!("{}: port {port} is no container port", self.name))
            ["containerPort"]
            .as_u64()
            .unwrap()
    }

    /// (probe kind, path, port) of every HTTP probe.
    pub fn probes(&self) -> Vec<(&'static str, String, u64)> {
        let container = self.container();
        ["livenessProbe", "readinessProbe", "startupProbe"]
            .into_iter()
            .filter_map(|kind| container.get(kind).map(|p| (kind, p)))
            .map(|(kind, probe)| {
                let http = &probe["httpGet"];
                let path = text(&http["path"], kind).to_owned();
                (kind, path, self.container_port(&http["port"]))
            })
            .collect()
    }

    pub fn pod_labels(&self) -> &Value {
        &self.deployment()["spec"]["template"]["metadata"]["labels"]
    }

    /// The pod's volumes by name.
    pub fn volumes(&self) -> BTreeMap<&str, &Value> {
        let volumes = self.pod()["volumes"].as_array().expect("volumes");
        volumes
            .iter()
            .map(|v| (text(&v["name"], "volumes[].name"), v))
            .collect()
    }

    /// The container's volume mounts by mount path.
    pub fn mounts(&self) -> BTreeMap<&str, &Value> {
        let mounts = self.container()["volumeMounts"]
            .as_array()
            .expect("volumeMounts");
        mounts
            .iter()
            .map(|m| (text(&m["mountPath"], "volumeMounts[].mountPath"), m))
            .collect()
    }

    /// Seconds of the container's `preStop` sleep (`exec: sleep N`), 0 without one.
    pub fn pre_stop_s(&self) -> u64 {
        let hook = &self.container()["lifecycle"]["preStop"];
        if hook.is_null() {
            return 0;
        }
        let command: Vec<&str> = hook["exec"]["command"]
            .as_array()
            .expect("preStop is an exec hook")
            .iter()
            .map(|v| v.as_str().expect("command words are strings"))
            .collect();
        match command.as_slice() {
            ["sleep", n] => n.parse().expect("sleep takes whole seconds"),
            other => panic!("{}: preStop must be `sleep N`, is {other:?}", self.name),
        }
    }

    pub fn grace_s(&self) -> u64 {
        self.pod()["terminationGracePeriodSeconds"]
            .as_u64()
            .expect("terminationGracePeriodSeconds is set")
    }
}

pub fn is_subset(labels: &Value, of: &Value) -> bool {
    let labels = labels.as_object().expect("labels");
    !labels.is_empty() && labels.iter().all(|(k, v)| of.get(k) == Some(v))
}
