//! The module layering of `src/`: which top-level module refers to which (`crate::X` in its
//! files, tests included), with no two modules referring to each other, directly or through
//! others, and no module of the planning core referring to one of the service.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Modules that need the `service` feature.
const SERVICE: [&str; 6] = ["app", "auth", "config", "http", "runner", "store"];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Top-level module → the top-level modules its files name as `crate::X`.
fn module_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let top = top.trim_end_matches(".rs").to_string();
        if top == "lib" || top == "main" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        let uses = graph.entry(top.clone()).or_default();
        for (i, _) in text.match_indices("crate::") {
            let name: String = text[i + 7..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                .collect();
            if !name.is_empty() && name != top {
                uses.insert(name);
            }
        }
    }
    graph
}

/// Every module reachable from `from`.
fn reachable(graph: &BTreeMap<String, BTreeSet<String>>, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack = vec![from.to_string()];
    while let Some(m) = stack.pop() {
        for next in graph.get(&m).into_iter().flatten() {
            if seen.insert(next.clone()) {
                stack.push(next.clone());
            }
        }
    }
    seen
}

#[test]
fn no_module_depends_on_itself_through_others() {
    let graph = module_graph();
    let listing: String = graph
        .iter()
        .map(|(m, uses)| {
            format!(
                "{m} -> {}\n",
                uses.iter().cloned().collect::<Vec<_>>().join(" ")
            )
        })
        .collect();
    for module in graph.keys() {
        assert!(
            !reachable(&graph, module).contains(module),
            "{module} reaches itself:\n{listing}"
        );
    }
}

#[test]
fn the_planning_core_refers_to_no_module_of_the_service() {
    let graph = module_graph();
    for (module, uses) in &graph {
        if SERVICE.contains(&module.as_str()) {
            continue;
        }
        let service: Vec<&String> = uses
            .iter()
            .filter(|u| SERVICE.contains(&u.as_str()))
            .collect();
        assert!(service.is_empty(), "{module} refers to {service:?}");
    }
}

/// The file-level layering: no file of `src/` reaches itself through others — inside a folder
/// as between folders. A file refers to another when one of its paths (`use` trees, paths in
/// code and in macro arguments, its inline modules' included) names an item that file
/// defines; a path through a re-export (`pub use` in a folder's `mod.rs`, a `use` in a
/// parent) is followed to the file that defines the item. A `pub use` is a module's front
/// door, not a need of its own: it refers to the file it re-exports from only where the
/// module's own code uses the name. Test code (`#[cfg(test)]` items) uses the files it
/// tests and the planner above them to build its cases; it is not part of the layering.
mod files {
    use proc_macro2::{TokenStream, TokenTree};
    use std::collections::{BTreeMap, BTreeSet};
    use std::path::{Path, PathBuf};
    use syn::visit::Visit;

    /// Module path from the crate root (`["planning", "plan"]`).
    type ModPath = Vec<String>;

    /// The crate's modules, each with the file that holds it (inline modules with their
    /// enclosing file), and every file's parsed text.
    pub struct Crate {
        modules: BTreeMap<ModPath, Module>,
        files: Vec<(ModPath, PathBuf, syn::File)>,
    }

    /// What a module holds: its file, the names it defines, the names its `use` items bring
    /// in (name → absolute path written) and its glob imports.
    #[derive(Default)]
    struct Module {
        file: PathBuf,
        defines: BTreeSet<String>,
        imports: BTreeMap<String, ModPath>,
        globs: Vec<ModPath>,
    }

    /// The names a `use` tree brings in: (name, path written) and the globs' prefixes.
    fn use_names(
        prefix: &mut ModPath,
        tree: &syn::UseTree,
        out: &mut Vec<(Option<String>, ModPath)>,
    ) {
        match tree {
            syn::UseTree::Path(p) => {
                prefix.push(p.ident.to_string());
                use_names(prefix, &p.tree, out);
                prefix.pop();
            }
            syn::UseTree::Name(n) => {
                let mut path = prefix.clone();
                let name = if n.ident == "self" {
                    prefix.last().cloned()
                } else {
                    path.push(n.ident.to_string());
                    Some(n.ident.to_string())
                };
                if let Some(name) = name {
                    out.push((Some(name), path));
                }
            }
            syn::UseTree::Rename(r) => {
                let mut path = prefix.clone();
                if r.ident != "self" {
                    path.push(r.ident.to_string());
                }
                out.push((Some(r.rename.to_string()), path));
            }
            syn::UseTree::Glob(_) => out.push((None, prefix.clone())),
            syn::UseTree::Group(g) => {
                for t in &g.items {
                    use_names(prefix, t, out);
                }
            }
        }
    }

    fn is_test_only(attrs: &[syn::Attribute]) -> bool {
        attrs.iter().any(|a| {
            a.path().is_ident("cfg") && a.parse_args::<syn::Ident>().is_ok_and(|arg| arg == "test")
        })
    }

    fn item_attrs(item: &syn::Item) -> &[syn::Attribute] {
        match item {
            syn::Item::Const(i) => &i.attrs,
            syn::Item::Enum(i) => &i.attrs,
            syn::Item::Fn(i) => &i.attrs,
            syn::Item::Impl(i) => &i.attrs,
            syn::Item::Macro(i) => &i.attrs,
            syn::Item::Mod(i) => &i.attrs,
            syn::Item::Static(i) => &i.attrs,
            syn::Item::Struct(i) => &i.attrs,
            syn::Item::Trait(i) => &i.attrs,
            syn::Item::Type(i) => &i.attrs,
            syn::Item::Use(i) => &i.attrs,
            _ => &[],
        }
    }

    fn item_name(item: &syn::Item) -> Option<String> {
        let ident = match item {
            syn::Item::Const(i) => &i.ident,
            syn::Item::Enum(i) => &i.ident,
            syn::Item::Fn(i) => &i.sig.ident,
            syn::Item::Macro(i) => i.ident.as_ref()?,
            syn::Item::Mod(i) => &i.ident,
            syn::Item::Static(i) => &i.ident,
            syn::Item::Struct(i) => &i.ident,
            syn::Item::Trait(i) => &i.ident,
            syn::Item::Type(i) => &i.ident,
            syn::Item::Union(i) => &i.ident,
            _ => return None,
        };
        Some(ident.to_string())
    }

    fn path_attr(attrs: &[syn::Attribute]) -> Option<String> {
        attrs.iter().find_map(|a| match &a.meta {
            syn::Meta::NameValue(nv) if nv.path.is_ident("path") => match &nv.value {
                syn::Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => Some(s.value()),
                _ => None,
            },
            _ => None,
        })
    }

    impl Crate {
        /// Reads the crate whose root file is `root` (`src/lib.rs`), following `mod`
        /// declarations (with `#[path]`).
        pub fn read(root: &Path) -> Crate {
            let mut krate = Crate {
                modules: BTreeMap::new(),
                files: Vec::new(),
            };
            krate.read_file(Vec::new(), root, true);
            krate
        }

        fn read_file(&mut self, module: ModPath, file: &Path, owns_dir: bool) {
            let text =
                std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            let parsed =
                syn::parse_file(&text).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            self.modules.entry(module.clone()).or_default().file = file.to_path_buf();
            let dir = if owns_dir {
                file.parent().unwrap().to_path_buf()
            } else {
                file.with_extension("")
            };
            self.read_items(&module, file, &dir, &parsed.items);
            self.files.push((module, file.to_path_buf(), parsed));
        }

        fn read_items(&mut self, module: &ModPath, file: &Path, dir: &Path, items: &[syn::Item]) {
            for item in items.iter().filter(|i| !is_test_only(item_attrs(i))) {
                let info = self.modules.entry(module.clone()).or_default();
                if let Some(name) = item_name(item) {
                    info.defines.insert(name);
                }
                if let syn::Item::Use(u) = item {
                    let mut names = Vec::new();
                    use_names(&mut Vec::new(), &u.tree, &mut names);
                    for (name, path) in names {
                        match name {
                            Some(name) => {
                                info.imports.insert(name, path);
                            }
                            None => info.globs.push(path),
                        }
                    }
                }
                let syn::Item::Mod(m) = item else { continue };
                let mut child = module.clone();
                child.push(m.ident.to_string());
                if let Some((_, inner)) = &m.content {
                    self.modules.entry(child.clone()).or_default().file = file.to_path_buf();
                    self.read_items(&child, file, &dir.join(m.ident.to_string()), inner);
                } else if let Some(path) = path_attr(&m.attrs) {
                    let target = file.parent().unwrap().join(path);
                    let owns = target.file_name().is_some_and(|n| n == "mod.rs");
                    self.read_file(child, &target, owns);
                } else {
                    let flat = dir.join(format!("{}.rs", m.ident));
                    if flat.exists() {
                        self.read_file(child, &flat, false);
                    } else {
                        self.read_file(child, &dir.join(m.ident.to_string()).join("mod.rs"), true);
                    }
                }
            }
        }

        /// The file that defines the item at `path` (absolute), re-exports followed: the file
        /// of the longest prefix that is a module, unless the next name is one that module
        /// imports, which is then resolved where it was imported from.
        fn file_of(&self, path: &[String], depth: usize) -> Option<&PathBuf> {
            let n = (0..=path.len())
                .rev()
                .find(|n| self.modules.contains_key(&path[..*n]))?;
            let (prefix, module) = (&path[..n], &self.modules[&path[..n]]);
            let Some(name) = path.get(n) else {
                return Some(&module.file);
            };
            if module.defines.contains(name) || depth > 16 {
                return Some(&module.file);
            }
            let rest = &path[n + 1..];
            if let Some(written) = module.imports.get(name) {
                let mut target = self.resolve(prefix, written)?;
                target.extend(rest.iter().cloned());
                return self.file_of(&target, depth + 1);
            }
            for glob in &module.globs {
                let Some(mut target) = self.resolve(prefix, glob) else {
                    continue;
                };
                if let Some(from) = self.modules.get(&target)
                    && (from.defines.contains(name) || from.imports.contains_key(name))
                {
                    target.push(name.clone());
                    target.extend(rest.iter().cloned());
                    return self.file_of(&target, depth + 1);
                }
            }
            Some(&module.file)
        }

        /// `path` as written in `module`, made absolute; `None` for paths into other crates
        /// or to items the path does not name through a module (local names, prelude).
        fn resolve(&self, module: &[String], path: &[String]) -> Option<ModPath> {
            let first = path.first()?;
            let mut abs: ModPath;
            let rest: &[String];
            match first.as_str() {
                "crate" => {
                    abs = Vec::new();
                    rest = &path[1..];
                }
                "self" => {
                    abs = module.to_vec();
                    rest = &path[1..];
                }
                "super" => {
                    abs = module.to_vec();
                    let supers = path.iter().take_while(|s| *s == "super").count();
                    for _ in 0..supers {
                        abs.pop()?;
                    }
                    rest = &path[supers..];
                }
                _ => {
                    let mut child = module.to_vec();
                    child.push(first.clone());
                    let local = self.modules.get(module).is_some_and(|m| {
                        m.imports.contains_key(first) || m.defines.contains(first)
                    });
                    if !self.modules.contains_key(&child) && !local {
                        return None;
                    }
                    abs = module.to_vec();
                    rest = path;
                }
            }
            abs.extend(rest.iter().cloned());
            Some(abs)
        }

        /// File → the other files it refers to.
        pub fn graph(&self) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
            self.why()
                .into_iter()
                .map(|(file, uses)| (file, uses.into_keys().collect()))
                .collect()
        }

        /// File → the other files it refers to, each with the first path that refers to it.
        pub fn why(&self) -> BTreeMap<PathBuf, BTreeMap<PathBuf, String>> {
            let mut graph = BTreeMap::new();
            for (module, file, parsed) in &self.files {
                let mut paths = Paths {
                    module: module.clone(),
                    found: Vec::new(),
                    reexports: Vec::new(),
                    idents: BTreeSet::new(),
                };
                paths.visit_file(parsed);
                let used = |(m, name): &(ModPath, String)| {
                    paths.idents.contains(&(m.clone(), name.clone()))
                };
                let needed: Vec<(ModPath, ModPath)> = paths
                    .reexports
                    .iter()
                    .filter(|(m, _, name)| {
                        name.as_ref().is_some_and(|n| used(&(m.clone(), n.clone())))
                    })
                    .map(|(m, path, _)| (m.clone(), path.clone()))
                    .collect();
                let uses: &mut BTreeMap<PathBuf, String> = graph.entry(file.clone()).or_default();
                for (in_module, path) in paths.found.into_iter().chain(needed) {
                    let Some(abs) = self.resolve(&in_module, &path) else {
                        continue;
                    };
                    if let Some(target) = self.file_of(&abs, 0)
                        && target != file
                    {
                        uses.entry(target.clone())
                            .or_insert_with(|| path.join("::"));
                    }
                }
            }
            graph
        }
    }

    /// Every path a file writes, with the module it is written in.
    struct Paths {
        module: ModPath,
        found: Vec<(ModPath, ModPath)>,
        /// Paths of `pub use` items, with the name each brings in (`None` for a glob).
        reexports: Vec<(ModPath, ModPath, Option<String>)>,
        /// The identifiers the code of each module uses, outside its `use` items.
        idents: BTreeSet<(ModPath, String)>,
    }

    impl Paths {
        fn use_tree(&mut self, prefix: &mut ModPath, tree: &syn::UseTree) {
            match tree {
                syn::UseTree::Path(p) => {
                    prefix.push(p.ident.to_string());
                    self.use_tree(prefix, &p.tree);
                    prefix.pop();
                }
                syn::UseTree::Name(n) => self.leaf(prefix, &n.ident),
                syn::UseTree::Rename(r) => self.leaf(prefix, &r.ident),
                syn::UseTree::Glob(_) => self.found.push((self.module.clone(), prefix.clone())),
                syn::UseTree::Group(g) => {
                    for t in &g.items {
                        self.use_tree(prefix, t);
                    }
                }
            }
        }

        fn leaf(&mut self, prefix: &ModPath, ident: &syn::Ident) {
            let mut path = prefix.clone();
            if ident != "self" {
                path.push(ident.to_string());
            }
            self.found.push((self.module.clone(), path));
        }

        /// Paths in macro arguments: every `a::b::c` run of the token stream.
        fn tokens(&mut self, tokens: TokenStream) {
            let flat: Vec<TokenTree> = tokens.into_iter().collect();
            let mut i = 0;
            while i < flat.len() {
                match &flat[i] {
                    TokenTree::Group(g) => {
                        self.tokens(g.stream());
                        i += 1;
                    }
                    TokenTree::Ident(first) => {
                        self.idents.insert((self.module.clone(), first.to_string()));
                        let after_colons = i >= 2
                            && matches!(&flat[i - 1], TokenTree::Punct(p) if p.as_char() == ':')
                            && matches!(&flat[i - 2], TokenTree::Punct(p) if p.as_char() == ':');
                        let mut path = vec![first.to_string()];
                        let mut j = i + 1;
                        while j + 2 < flat.len()
                            && matches!(&flat[j], TokenTree::Punct(p) if p.as_char() == ':')
                            && matches!(&flat[j + 1], TokenTree::Punct(p) if p.as_char() == ':')
                        {
                            let TokenTree::Ident(next) = &flat[j + 2] else {
                                break;
                            };
                            path.push(next.to_string());
                            j += 3;
                        }
                        if path.len() > 1 && !after_colons {
                            self.found.push((self.module.clone(), path));
                        }
                        i = j;
                    }
                    _ => i += 1,
                }
            }
        }
    }

    impl<'ast> Visit<'ast> for Paths {
        fn visit_item(&mut self, item: &'ast syn::Item) {
            if !is_test_only(item_attrs(item)) {
                syn::visit::visit_item(self, item);
            }
        }

        fn visit_item_mod(&mut self, m: &'ast syn::ItemMod) {
            self.module.push(m.ident.to_string());
            syn::visit::visit_item_mod(self, m);
            self.module.pop();
        }

        fn visit_item_use(&mut self, u: &'ast syn::ItemUse) {
            if matches!(u.vis, syn::Visibility::Inherited) {
                self.use_tree(&mut Vec::new(), &u.tree);
            } else {
                let mut names = Vec::new();
                use_names(&mut Vec::new(), &u.tree, &mut names);
                for (name, path) in names {
                    self.reexports.push((self.module.clone(), path, name));
                }
            }
        }

        fn visit_ident(&mut self, ident: &'ast proc_macro2::Ident) {
            self.idents.insert((self.module.clone(), ident.to_string()));
        }

        // `pub(in crate::x)` names the module an item is visible in, not one it uses.
        fn visit_vis_restricted(&mut self, _: &'ast syn::VisRestricted) {}

        fn visit_path(&mut self, p: &'ast syn::Path) {
            let segments: ModPath = p.segments.iter().map(|s| s.ident.to_string()).collect();
            // `::name::…` names another crate.
            if segments.len() > 1 && p.leading_colon.is_none() {
                self.found.push((self.module.clone(), segments));
            }
            syn::visit::visit_path(self, p);
        }

        fn visit_macro(&mut self, m: &'ast syn::Macro) {
            self.tokens(m.tokens.clone());
            syn::visit::visit_macro(self, m);
        }
    }

    /// The circles of the graph: its strongly connected components of more than one file
    /// (Tarjan), each sorted.
    pub fn circles(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
        struct Tarjan<'a> {
            graph: &'a BTreeMap<PathBuf, BTreeSet<PathBuf>>,
            index: BTreeMap<&'a PathBuf, (usize, usize)>,
            stack: Vec<&'a PathBuf>,
            on_stack: BTreeSet<&'a PathBuf>,
            out: Vec<Vec<PathBuf>>,
        }
        impl<'a> Tarjan<'a> {
            fn visit(&mut self, v: &'a PathBuf) {
                let n = self.index.len();
                self.index.insert(v, (n, n));
                self.stack.push(v);
                self.on_stack.insert(v);
                for w in self.graph.get(v).into_iter().flatten() {
                    if !self.index.contains_key(w) {
                        self.visit(w);
                        let low_w = self.index[w].1;
                        let e = self.index.get_mut(v).unwrap();
                        e.1 = e.1.min(low_w);
                    } else if self.on_stack.contains(w) {
                        let idx_w = self.index[w].0;
                        let e = self.index.get_mut(v).unwrap();
                        e.1 = e.1.min(idx_w);
                    }
                }
                let (idx, low) = self.index[v];
                if idx == low {
                    let mut component = Vec::new();
                    while let Some(w) = self.stack.pop() {
                        self.on_stack.remove(w);
                        component.push(w.clone());
                        if w == v {
                            break;
                        }
                    }
                    if component.len() > 1 {
                        component.sort();
                        self.out.push(component);
                    }
                }
            }
        }
        let mut t = Tarjan {
            graph,
            index: BTreeMap::new(),
            stack: Vec::new(),
            on_stack: BTreeSet::new(),
            out: Vec::new(),
        };
        for v in graph.keys() {
            if !t.index.contains_key(v) {
                t.visit(v);
            }
        }
        t.out
    }

    /// Each circle's references between its files, with the path behind each.
    fn explain(
        root: &Path,
        why: &BTreeMap<PathBuf, BTreeMap<PathBuf, String>>,
        circles: &[Vec<PathBuf>],
    ) -> String {
        let name = |f: &PathBuf| f.strip_prefix(root).unwrap_or(f).display().to_string();
        let mut out = String::new();
        for circle in circles {
            out.push_str(&format!("circle of {} files:\n", circle.len()));
            for file in circle {
                for (target, path) in &why[file] {
                    if circle.contains(target) {
                        out.push_str(&format!("  {} -> {} ({path})\n", name(file), name(target)));
                    }
                }
            }
        }
        out
    }

    fn report(root: &Path, circles: &[Vec<PathBuf>]) -> String {
        circles
            .iter()
            .map(|c| {
                let names: Vec<String> = c
                    .iter()
                    .map(|f| f.strip_prefix(root).unwrap_or(f).display().to_string())
                    .collect();
                format!("  {}\n", names.join(" ⇄ "))
            })
            .collect()
    }

    fn fixture(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/layers")
            .join(name)
    }

    #[test]
    fn no_file_of_src_reaches_itself_through_others() {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let krate = Crate::read(&src.join("lib.rs"));
        let circles = circles(&krate.graph());
        assert!(
            circles.is_empty(),
            "{} file circles:\n{}",
            circles.len(),
            explain(&src, &krate.why(), &circles)
        );
    }

    #[test]
    fn a_circle_between_two_files_of_a_folder_is_found() {
        let root = fixture("circle");
        let circles = circles(&Crate::read(&root.join("lib.rs")).graph());
        let names = report(&root, &circles);
        assert_eq!(names, "  shapes/area.rs ⇄ shapes/square.rs\n", "{names}");
    }

    #[test]
    fn a_circle_through_a_folders_reexports_is_found_between_the_defining_files() {
        let root = fixture("reexport");
        let circles = circles(&Crate::read(&root.join("lib.rs")).graph());
        let names = report(&root, &circles);
        assert_eq!(names, "  shapes/circle.rs ⇄ shapes/shape.rs\n", "{names}");
    }

    #[test]
    fn files_importing_each_other_directly_in_one_direction_pass() {
        let root = fixture("layered");
        let krate = Crate::read(&root.join("lib.rs"));
        let graph = krate.graph();
        assert!(circles(&graph).is_empty());
        let area = &graph[&root.join("shapes/area.rs")];
        assert!(area.contains(&root.join("shapes/square.rs")), "{graph:?}");
        assert!(area.contains(&root.join("units.rs")), "{graph:?}");
    }
}
