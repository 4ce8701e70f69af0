//! How a decompressed block's channels lie, for the readers of blocks: the scan-line reader ([`super::scanline`])
//! splits a block by it, and B44 ([`super::b44`]) decodes one into it.

/// How one channel lies in one block.
#[derive(Clone, Copy, Debug)]
pub(super) struct ChannelLayout {
    /// Samples per line of this channel.
    pub width: usize,
    /// Lines of this channel in the block.
    pub height: usize,
    /// Every how many lines the channel has samples.
    pub y_sampling: usize,
    /// HALF (2 bytes); else FLOAT or UINT (4 bytes).
    pub half: bool,
    /// UINT.
    pub uint: bool,
    /// B44's `pLinear` flag.
    pub linear: bool,
}

impl ChannelLayout {
    pub(super) fn sample_bytes(&self) -> usize {
        if self.half {
            2
        } else {
            4
        }
    }

    pub(super) fn bytes(&self) -> usize {
        self.width * self.height * self.sample_bytes()
    }

    /// A 4-byte sample (little-endian, as stored) to f32.
    pub(super) fn value(&self, b: [u8; 4]) -> f32 {
        if self.uint {
            u32::from_le_bytes(b) as f32
        } else {
            f32::from_le_bytes(b)
        }
    }

    /// A HALF channel of `width` × `height` samples, every line.
    #[cfg(test)]
    pub(super) fn half(width: usize, height: usize, linear: bool) -> Self {
        Self { width, height, y_sampling: 1, half: true, uint: false, linear }
    }
}
