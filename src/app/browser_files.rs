//! Files in a browser (wasm32): the browser's file picker for Open… and Open measured…, and
//! downloads for Save as… and Save CSV…. The page cannot name a path on the disk; the user picks
//! the file and the browser hands over its text, and a file written goes to the browser's
//! downloads.
//!
//! Reading a picked file is asynchronous: [`pick`] returns at once, and the text arrives in a
//! later frame through [`take`] (the app drains it every frame and wakes for it).

use eframe::egui;
use std::cell::RefCell;
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::Closure;

use super::DialogKind;

/// A file the user picked, read: what it was picked for, its name, its text or why it could not
/// be read.
pub(super) struct Picked {
    pub(super) kind: DialogKind,
    pub(super) name: String,
    pub(super) text: Result<String, String>,
}

thread_local! {
    /// Files read and not yet taken, with what they were picked for.
    static INBOX: RefCell<Vec<Picked>> = const { RefCell::new(Vec::new()) };
}

/// Opens the browser's file picker for one file of the types `accept` names (`.toml`); once the
/// user has picked one its text is read and handed out by [`take`] with `kind`, and `ctx` wakes.
/// Picking nothing hands out nothing.
pub(super) fn pick(kind: DialogKind, accept: &str, ctx: &egui::Context) -> Result<(), String> {
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("the page has no document")?;
    let input = document
        .create_element("input")
        .map_err(|_| "cannot make a file input")?
        .dyn_into::<web_sys::HtmlInputElement>()
        .map_err(|_| "cannot make a file input")?;
    input.set_type("file");
    input.set_accept(accept);
    let _ = input.set_attribute("style", "display:none");
    let _ = input.set_attribute("data-hydrodrive-picker", accept);
    if let Some(body) = document.body() {
        let _ = body.append_child(&input);
    }
    let ctx = ctx.clone();
    let picked = input.clone();
    let on_change = Closure::once_into_js(move || {
        let file = picked.files().and_then(|f| f.get(0));
        picked.remove();
        let Some(file) = file else {
            return;
        };
        let name = file.name();
        wasm_bindgen_futures::spawn_local(async move {
            let text = wasm_bindgen_futures::JsFuture::from(file.text())
                .await
                .map_err(|e| format!("{name}: the browser could not read the file ({e:?})"))
                .and_then(|v| {
                    v.as_string()
                        .ok_or_else(|| format!("{name}: the file is not text"))
                });
            INBOX.with(|i| i.borrow_mut().push(Picked { kind, name, text }));
            ctx.request_repaint();
        });
    });
    input.set_onchange(Some(on_change.unchecked_ref()));
    // Picking nothing fires `cancel`, not `change`: the input goes then too.
    let cancelled = input.clone();
    let on_cancel = Closure::once_into_js(move || cancelled.remove());
    let _ = input.add_event_listener_with_callback("cancel", on_cancel.unchecked_ref());
    input.click();
    Ok(())
}

/// The files read since the last call.
pub(super) fn take() -> Vec<Picked> {
    INBOX.with(|i| std::mem::take(&mut *i.borrow_mut()))
}

/// Offers `bytes` as a download named `name` of the MIME type `mime`.
pub(super) fn download(name: &str, mime: &str, bytes: &[u8]) -> Result<(), String> {
    let document = web_sys::window()
        .and_then(|w| w.document())
        .ok_or("the page has no document")?;
    let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)
        .map_err(|_| format!("{name}: the browser refused to make the file"))?;
    let url = web_sys::Url::create_object_url_with_blob(&blob)
        .map_err(|_| format!("{name}: the browser refused to make the file"))?;
    let a = document
        .create_element("a")
        .map_err(|_| "cannot make a link")?
        .dyn_into::<web_sys::HtmlAnchorElement>()
        .map_err(|_| "cannot make a link")?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    // The download reads the object's URL after this returns: let it go a minute later.
    if let Some(window) = web_sys::window() {
        let revoke = Closure::once_into_js(move || {
            let _ = web_sys::Url::revoke_object_url(&url);
        });
        let _ = window
            .set_timeout_with_callback_and_timeout_and_arguments_0(revoke.unchecked_ref(), 60_000);
    }
    Ok(())
}
