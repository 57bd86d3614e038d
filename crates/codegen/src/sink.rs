//! Where generated code goes: the text itself (`String`), or only its length in bytes
//! ([`Length`]), so that the size of an output is known without holding its text. Both back
//! ends write through a [`Sink`], so the two can never disagree.

/// A destination for generated text.
pub(crate) trait Sink: Default {
    fn push_str(&mut self, text: &str);
    /// Adds what another sink of the same kind took, after what this one has.
    fn append(&mut self, other: Self);
}

impl Sink for String {
    fn push_str(&mut self, text: &str) {
        String::push_str(self, text);
    }

    fn append(&mut self, other: String) {
        String::push_str(self, &other);
    }
}

/// The bytes of the text written, without the text.
#[derive(Default)]
pub(crate) struct Length(pub(crate) usize);

impl Sink for Length {
    fn push_str(&mut self, text: &str) {
        self.0 += text.len();
    }

    fn append(&mut self, other: Length) {
        self.0 += other.0;
    }
}
