//! The replay page: one HTML file with three.js, the viewer and the recording inlined.

use crate::recording::Recording;

/// three.js 0.187.0 bundled as one script defining `THREE` (`vendor/three/README.md`).
const THREE: &str = include_str!("../../../vendor/three/three.iife.min.js");
/// three.js's licence, shipped inside every page.
const THREE_LICENSE: &str = include_str!("../../../vendor/three/LICENSE");
const VIEWER_JS: &str = include_str!("viewer/viewer.js");
const VIEWER_CSS: &str = include_str!("viewer/viewer.css");
const PAGE: &str = include_str!("viewer/page.html");

/// Characters that must not appear raw inside an HTML text or comment.
fn escape_html(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The self-contained replay page of `recording`: it opens from a file in any current browser
/// with no network and no server. The recording's configuration track is left out (the viewer
/// draws the body poses).
pub fn replay_html(recording: &Recording) -> String {
    let mut drawn = recording.clone();
    drawn.configuration = None;
    // Inside <script>, "</" could close the element: JSON allows "<\/" for "</".
    let data = drawn.to_json().replace("</", "<\\/");
    let licence = THREE_LICENSE.replace("--", "- -");
    PAGE.replace("{{TITLE}}", &escape_html(&recording.title))
        .replace("{{CSS}}", VIEWER_CSS)
        .replace("{{THREE_LICENSE}}", &licence)
        .replace("{{THREE}}", THREE)
        .replace("{{VIEWER}}", VIEWER_JS)
        .replace("{{DATA}}", &data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inlined_scripts_cannot_close_their_script_element() {
        for (name, text) in [("three.js", THREE), ("viewer", VIEWER_JS)] {
            assert!(
                !text.to_ascii_lowercase().contains("</script"),
                "{name} contains </script"
            );
            assert!(!text.contains("{{"), "{name} contains a template marker");
        }
    }
}
