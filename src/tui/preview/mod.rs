//! Camera previews: what a screen asks for ([`spec`]), pixels ([`compose`]), terminal
//! encodings ([`encode`]) and the thread that does the work off the UI loop ([`worker`]).

pub mod compose;
pub mod encode;
pub mod spec;
pub mod worker;

pub use encode::{EncodeError, Picture};
pub use spec::{
    DetectSpec, Detected, Mark, MaskSpec, MaskSummary, PaneId, PaneKind, PanePicture, PaneSpec,
    PreviewError, PreviewSet, PreviewSpec, PreviewStyle,
};
pub use worker::{Job, PreviewWorker, Renderer, spawn_worker};
