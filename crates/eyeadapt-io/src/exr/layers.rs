//! Layers of an OpenEXR part and the one that holds the picture.
//!
//! OpenEXR names a channel `layer.channel` (`ViewLayer.Combined.R` is channel `R` of layer `ViewLayer.Combined`;
//! OpenEXR's `ChannelList::layers`); the channels without a period form the unprefixed layer `""`. Renderers write
//! their passes as layers beside the beauty pass: Blender's Cycles `ViewLayer.Combined`, `ViewLayer.AO`,
//! `ViewLayer.Depth`, …; Nuke and Houdini `layer.red` or `layer.R`. The channels are stored in alphabetical order,
//! so the first layer with colour is rarely the beauty pass (Blender's AO comes before Combined).

use crate::error::FileErrorKind;

/// Channels that share a name prefix, in the order of the file (channel names without the view component).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layer {
    /// The prefix: everything before the last period of the channels' names, `""` for unprefixed channels.
    pub name: String,
    /// The channels' names without the prefix (`R`, `G`, `B`, `A`, `Z`, …).
    pub channels: Vec<String>,
}

impl Layer {
    /// The layer's name for a message ([`label`]).
    pub fn display_name(&self) -> &str {
        label(&self.name)
    }

    /// The full name in the file of the layer's channel `short`.
    fn full(&self, short: &str) -> String {
        if self.name.is_empty() {
            short.to_string()
        } else {
            format!("{}.{short}", self.name)
        }
    }

    /// The channel whose name is one of `names`, compared without case (`R`, `r`, `red`, `Red`).
    fn find(&self, names: &[&str]) -> Option<String> {
        self.channels.iter().find(|c| names.iter().any(|n| c.eq_ignore_ascii_case(n))).map(|c| self.full(c))
    }

    /// The channels that make a picture of this layer, with their names in the file.
    pub(super) fn pick(&self) -> Option<Pick> {
        let colour = [["r", "red"], ["g", "green"], ["b", "blue"]].map(|n| self.find(&n));
        if let [Some(r), Some(g), Some(b)] = colour {
            return Some(Pick::Rgb([r, g, b]));
        }
        let exact = |n: &str| self.channels.iter().any(|c| c == n).then(|| self.full(n));
        // Y beside X or Z is a vector (Blender's Normal, Position, Vector), not luminance.
        if let Some(y) = exact("Y").filter(|_| exact("X").is_none() && exact("Z").is_none()) {
            return Some(match (exact("RY"), exact("BY")) {
                (None, None) => Pick::Grey(y),
                (ry, by) => Pick::Yc { y, ry, by },
            });
        }
        // An adaptation map that `eyeadapt map --save-adaptation` wrote: the cones' adaptation luminance, read as grey.
        exact(ADAPTATION_CONE_CHANNEL).filter(|_| self.name.is_empty()).map(Pick::Grey)
    }

    /// Whether it is the pass a renderer calls its final picture: Blender's `Combined` (in `ViewLayer.Combined`),
    /// `beauty` (Arnold, RenderMan, Houdini), `rgba` (Nuke), `main`.
    fn is_beauty(&self) -> bool {
        let last = self.name.rsplit('.').next().unwrap_or_default();
        ["combined", "beauty", "rgba", "main"].iter().any(|b| last.eq_ignore_ascii_case(b))
    }
}

/// A layer's name for a message: `(unprefixed)` for `""`.
pub fn label(name: &str) -> &str {
    if name.is_empty() {
        "(unprefixed)"
    } else {
        name
    }
}

/// The channels a picture is made of, by their names in the file.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Pick {
    /// R, G, B.
    Rgb([String; 3]),
    /// Luminance only.
    Grey(String),
    /// Luminance and chroma: Y with RY and/or BY (OpenEXR's `rgbaChannels` takes either as chroma).
    Yc { y: String, ry: Option<String>, by: Option<String> },
}

impl Pick {
    pub(super) fn names(&self) -> Vec<String> {
        match self {
            Pick::Rgb(c) => c.to_vec(),
            Pick::Grey(y) => vec![y.clone()],
            Pick::Yc { y, ry, by } => [Some(y), ry.as_ref(), by.as_ref()].into_iter().flatten().cloned().collect(),
        }
    }

    /// The same channels under other names (`rename` maps a name without the view to its name in the file).
    pub(super) fn renamed(self, rename: impl Fn(&str) -> String) -> Pick {
        match self {
            Pick::Rgb(c) => Pick::Rgb(c.map(|n| rename(&n))),
            Pick::Grey(y) => Pick::Grey(rename(&y)),
            Pick::Yc { y, ry, by } => {
                Pick::Yc { y: rename(&y), ry: ry.as_deref().map(&rename), by: by.as_deref().map(&rename) }
            }
        }
    }
}

/// The channels of an adaptation map (`eyeadapt map --save-adaptation`): `I_A` of cones and of rods (Eq. 8-10,
/// cd/m²) and the mesopic factor (Eq. 11). A file with them and no colour is read as the cones' `I_A` in grey.
pub const ADAPTATION_CHANNELS: [&str; 3] = [ADAPTATION_CONE_CHANNEL, "I_A_rod", "mesopic"];

/// The cones' adaptation luminance in an adaptation map.
const ADAPTATION_CONE_CHANNEL: &str = "I_A_cone";

/// The layers of a part whose channels are `names`, in order of first appearance.
pub fn layers(names: &[String]) -> Vec<Layer> {
    let mut out: Vec<Layer> = Vec::new();
    for name in names {
        let (prefix, short) = name.rsplit_once('.').unwrap_or(("", name));
        match out.iter_mut().find(|l| l.name == prefix) {
            Some(l) => l.channels.push(short.to_string()),
            None => out.push(Layer { name: prefix.to_string(), channels: vec![short.to_string()] }),
        }
    }
    out
}

/// Why a layer was read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reason {
    /// `--layer` named it.
    Asked,
    /// The unprefixed `R`, `G`, `B`.
    Unprefixed,
    /// The renderer's beauty pass (`Layer::is_beauty`).
    Beauty,
    /// The first layer with colour channels: no unprefixed colour and no beauty pass.
    FirstColour,
    /// No layer has colour: the first with luminance (unprefixed first).
    Luminance,
}

impl Reason {
    /// In words, for `info` and `map -v`.
    pub fn describe(self) -> &'static str {
        match self {
            Reason::Asked => "asked for",
            Reason::Unprefixed => "the unprefixed R, G, B",
            Reason::Beauty => "the renderer's beauty pass",
            Reason::FirstColour => "the first layer with R, G, B: no unprefixed colour and no beauty pass",
            Reason::Luminance => "luminance: no layer has R, G, B",
        }
    }
}

/// The layer to read of `layers` and its channels: `asked` by its full name or, if it names one layer alone, by
/// its last components (`Combined` for `ViewLayer.Combined`); else by the order of [`Reason`].
pub(super) fn choose(layers: &[Layer], asked: Option<&str>) -> Result<(usize, Pick, Reason), FileErrorKind> {
    let picks: Vec<Option<Pick>> = layers.iter().map(Layer::pick).collect();
    if let Some(asked) = asked {
        let i = find(layers, asked)?;
        return match &picks[i] {
            Some(p) => Ok((i, p.clone(), Reason::Asked)),
            None => Err(FileErrorKind::NoSuchSelection(format!(
                "layer '{}' holds {}, not R, G, B or Y (layers: {})",
                layers[i].display_name(),
                layers[i].channels.join(","),
                list(layers)
            ))),
        };
    }
    let colour = |i: &usize| matches!(picks[*i], Some(Pick::Rgb(_)));
    let all = 0..layers.len();
    let found = all
        .clone()
        .find(|i| colour(i) && layers[*i].name.is_empty())
        .map(|i| (i, Reason::Unprefixed))
        .or_else(|| all.clone().find(|i| colour(i) && layers[*i].is_beauty()).map(|i| (i, Reason::Beauty)))
        .or_else(|| all.clone().find(colour).map(|i| (i, Reason::FirstColour)))
        .or_else(|| {
            all.clone().find(|i| picks[*i].is_some() && layers[*i].name.is_empty()).map(|i| (i, Reason::Luminance))
        })
        .or_else(|| all.clone().find(|i| picks[*i].is_some()).map(|i| (i, Reason::Luminance)));
    let (i, reason) =
        found.ok_or_else(|| FileErrorKind::Unsupported(format!("no R, G, B or Y channels ({})", list(layers))))?;
    Ok((i, picks[i].clone().expect("found by its pick"), reason))
}

/// The index of the layer `asked` names (see [`choose`]).
fn find(layers: &[Layer], asked: &str) -> Result<usize, FileErrorKind> {
    if let Some(i) = layers.iter().position(|l| l.name == asked) {
        return Ok(i);
    }
    let tail = format!(".{asked}");
    let matching: Vec<usize> = (0..layers.len()).filter(|&i| layers[i].name.ends_with(&tail)).collect();
    match matching.as_slice() {
        [i] => Ok(*i),
        [] => Err(FileErrorKind::NoSuchSelection(format!("no layer named '{asked}' (layers: {})", list(layers)))),
        several => {
            let names: Vec<&str> = several.iter().map(|&i| layers[i].name.as_str()).collect();
            Err(FileErrorKind::NoSuchSelection(format!("layer '{asked}' is ambiguous: {}", names.join(", "))))
        }
    }
}

/// The layers for a message: `name (channels)`, comma-separated.
pub fn list(layers: &[Layer]) -> String {
    let each: Vec<String> = layers.iter().map(|l| format!("{} ({})", l.display_name(), l.channels.join(","))).collect();
    each.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    /// A Cycles multilayer file's channels, in the alphabetical order OpenEXR stores them.
    const BLENDER: [&str; 14] = [
        "ViewLayer.AO.B",
        "ViewLayer.AO.G",
        "ViewLayer.AO.R",
        "ViewLayer.Combined.A",
        "ViewLayer.Combined.B",
        "ViewLayer.Combined.G",
        "ViewLayer.Combined.R",
        "ViewLayer.Depth.Z",
        "ViewLayer.DiffCol.B",
        "ViewLayer.DiffCol.G",
        "ViewLayer.DiffCol.R",
        "ViewLayer.Normal.X",
        "ViewLayer.Normal.Y",
        "ViewLayer.Normal.Z",
    ];

    fn chosen(list: &[&str], asked: Option<&str>) -> Result<(String, Vec<String>, Reason), FileErrorKind> {
        let l = layers(&names(list));
        choose(&l, asked).map(|(i, p, r)| (l[i].name.clone(), p.names(), r))
    }

    #[test]
    fn channels_are_grouped_by_the_prefix_before_the_last_period() {
        let l = layers(&names(&["A", "B", "G", "R", "diffuse.B", "diffuse.G", "diffuse.R", "depth.Z"]));
        let got: Vec<(&str, Vec<&str>)> =
            l.iter().map(|l| (l.name.as_str(), l.channels.iter().map(String::as_str).collect())).collect();
        assert_eq!(got, vec![("", vec!["A", "B", "G", "R"]), ("diffuse", vec!["B", "G", "R"]), ("depth", vec!["Z"])]);
    }

    #[test]
    fn blender_combined_is_read_before_the_ao_pass_that_comes_first() {
        let (name, used, reason) = chosen(&BLENDER, None).unwrap();
        assert_eq!(name, "ViewLayer.Combined");
        assert_eq!(used, ["ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B"]);
        assert_eq!(reason, Reason::Beauty);
    }

    #[test]
    fn unprefixed_colour_comes_before_a_beauty_pass_and_beauty_before_the_first_colour() {
        let (name, _, reason) = chosen(&["B", "G", "R", "beauty.B", "beauty.G", "beauty.R"], None).unwrap();
        assert_eq!((name.as_str(), reason), ("", Reason::Unprefixed));
        let (name, _, reason) = chosen(&["a.B", "a.G", "a.R", "b.B", "b.G", "b.R"], None).unwrap();
        assert_eq!((name.as_str(), reason), ("a", Reason::FirstColour));
    }

    #[test]
    fn lower_case_and_spelled_out_colour_channels_are_read() {
        let (_, used, _) = chosen(&["rgba.blue", "rgba.green", "rgba.red"], None).unwrap();
        assert_eq!(used, ["rgba.red", "rgba.green", "rgba.blue"]);
        let (_, used, _) = chosen(&["b", "g", "r"], None).unwrap();
        assert_eq!(used, ["r", "g", "b"]);
    }

    #[test]
    fn a_layer_is_found_by_its_full_name_or_its_last_components() {
        assert_eq!(chosen(&BLENDER, Some("ViewLayer.AO")).unwrap().0, "ViewLayer.AO");
        let (name, _, reason) = chosen(&BLENDER, Some("DiffCol")).unwrap();
        assert_eq!((name.as_str(), reason), ("ViewLayer.DiffCol", Reason::Asked));
    }

    #[test]
    fn an_unknown_layer_lists_the_layers_and_an_ambiguous_one_its_candidates() {
        let e = chosen(&BLENDER, Some("Glossy")).unwrap_err().to_string();
        assert!(e.contains("no layer named 'Glossy'") && e.contains("ViewLayer.Combined (A,B,G,R)"), "{e}");
        let e = chosen(&["one.beauty.R", "one.beauty.G", "one.beauty.B", "two.beauty.R"], Some("beauty"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("ambiguous: one.beauty, two.beauty"), "{e}");
    }

    #[test]
    fn depth_and_vectors_are_not_pictures() {
        let e = chosen(&BLENDER, Some("Depth")).unwrap_err().to_string();
        assert!(e.contains("'ViewLayer.Depth' holds Z"), "{e}");
        // Y of a normal is not luminance; a Y layer alone is.
        assert!(chosen(&["N.X", "N.Y", "N.Z"], None).is_err());
        let (name, used, reason) = chosen(&["N.X", "N.Y", "N.Z", "lum.Y"], None).unwrap();
        assert_eq!((name.as_str(), used, reason), ("lum", vec!["lum.Y".to_string()], Reason::Luminance));
    }

    #[test]
    fn unprefixed_luminance_comes_before_a_luminance_layer_that_sorts_first() {
        let (name, used, reason) = chosen(&["AO.Y", "Y"], None).unwrap();
        assert_eq!((name.as_str(), used, reason), ("", vec!["Y".to_string()], Reason::Luminance));
    }

    #[test]
    fn luminance_with_chroma_and_the_adaptation_map_are_read() {
        let (_, used, _) = chosen(&["BY", "RY", "Y"], None).unwrap();
        assert_eq!(used, ["Y", "RY", "BY"]);
        let (_, used, _) = chosen(&ADAPTATION_CHANNELS, None).unwrap();
        assert_eq!(used, [ADAPTATION_CONE_CHANNEL]);
    }
}
