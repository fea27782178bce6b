//! Where the model file is: the path written in `#[crane(model = "...")]`, looked up in
//! `CRANE_MODEL_DIR` (if set), then in the directory of the crate that uses the derive and
//! its ancestors (see the crate documentation for why).

use std::path::{Path, PathBuf};
use syn::{DeriveInput, LitStr};

/// The string literal of `#[crane(model = "...")]`.
pub fn model_path(input: &DeriveInput) -> syn::Result<LitStr> {
    let mut path = None;
    for attr in input.attrs.iter().filter(|a| a.path().is_ident("crane")) {
        attr.parse_nested_meta(|meta| {
            if meta.path.is_ident("model") {
                path = Some(meta.value()?.parse::<LitStr>()?);
                Ok(())
            } else {
                Err(meta.error("expected `model = \"path/to/model.ron\"`"))
            }
        })?;
    }
    path.ok_or_else(|| {
        syn::Error::new_spanned(
            &input.ident,
            "missing `#[crane(model = \"path/to/model.ron\")]`",
        )
    })
}

fn manifest_dir() -> PathBuf {
    std::env::var_os("CARGO_MANIFEST_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// `written` relative to `CRANE_MODEL_DIR` if set, else to `CARGO_MANIFEST_DIR` or its nearest
/// ancestor holding it.
pub fn resolve(written: &str) -> Option<PathBuf> {
    let p = Path::new(written);
    if p.is_absolute() {
        return p.is_file().then(|| p.to_path_buf());
    }
    let base = std::env::var_os("CRANE_MODEL_DIR").map(PathBuf::from);
    let manifest = manifest_dir();
    base.iter()
        .map(|d| d.join(p))
        .chain(manifest.ancestors().map(|d| d.join(p)))
        .find(|c| c.is_file())
}
