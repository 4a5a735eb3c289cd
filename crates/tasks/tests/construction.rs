//! Task constructors refuse what cannot make a task: unknown names, bad axes, frames on one
//! rigid body for a relative task, empty or repeated name lists.

use saffron_multibody::{load_urdf, Model, Root};
use saffron_tasks::{Task, TaskError};
use std::path::Path;

fn biped() -> Model {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/biped.urdf");
    load_urdf(path, Root::FreeFlyer).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_relative_task_between_frames_of_one_body_is_refused() {
    let model = biped();
    // The pelvis link and its own frame on the root body.
    let same = Task::relative_frame_position(&model, "pelvis", "pelvis", &[0, 1, 2]);
    assert_eq!(
        same,
        Err(TaskError::SameBody {
            frame: "pelvis".into(),
            base: "pelvis".into()
        })
    );
    assert!(matches!(
        Task::relative_orientation(&model, "pelvis", "pelvis"),
        Err(TaskError::SameBody { .. })
    ));
    assert!(
        Task::relative_frame_position(&model, "left_ankle_roll_link", "pelvis", &[0, 1, 2]).is_ok()
    );
}

#[test]
fn empty_and_repeated_name_lists_are_refused() {
    let model = biped();
    assert_eq!(
        Task::contact_frames(&model, &[]),
        Err(TaskError::Empty("contact"))
    );
    assert_eq!(
        Task::contact_frames(&model, &["left_ankle_roll_link", "left_ankle_roll_link"]),
        Err(TaskError::Duplicate("left_ankle_roll_link".into()))
    );
    assert_eq!(
        Task::joint_posture(&model, &[]),
        Err(TaskError::Empty("posture"))
    );
    assert_eq!(
        Task::joint_posture(
            &model,
            &["waist_yaw_joint", "neck_yaw_joint", "waist_yaw_joint"]
        ),
        Err(TaskError::Duplicate("waist_yaw_joint".into()))
    );
    assert!(Task::joint_posture(&model, &["waist_yaw_joint", "neck_yaw_joint"]).is_ok());
}

#[test]
fn unknown_names_and_bad_axes_are_refused() {
    let model = biped();
    assert_eq!(
        Task::contact_frames(&model, &["no_such_link"]),
        Err(TaskError::UnknownFrame("no_such_link".into()))
    );
    assert_eq!(
        Task::joint_posture(&model, &["no_such_joint"]),
        Err(TaskError::UnknownJoint("no_such_joint".into()))
    );
    assert_eq!(
        Task::center_of_mass(&[0, 0]),
        Err(TaskError::BadAxes(vec![0, 0]))
    );
    assert_eq!(Task::center_of_mass(&[3]), Err(TaskError::BadAxes(vec![3])));
}
