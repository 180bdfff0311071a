# The analysis settings (docs/analysis.md). Schema: nodgaze.analysis.config.AnalysisConfig — every key and
# its default lives there (gaze_model, nod_model: null = the shipped models; max_frames, video, video_every,
# video_mode (inline = written during the frame loop | after = a second pass), video_buffer_mb (inline: the frames waiting),
# gaze_batch (eye crops per gaze-model call),
# snapshot_frame, camera.{fx,fy,cx,cy}, rgb_max_rms_px, video_pose (identity_fit|mean_face_pnp), video_pose_contrast,
# rgb_fit.{n_shape,keyframes,min_cutoff_hz,beta,contour_landmarks (fixed|off),chin_jaw_gain (the chin moved by the
# jaw's opening read from the lips, 0 = off),klt_window_px,neck_speed_mm_s (the
# head-on-neck prior, 0 = off),neck_pivot_down_mm,neck_pivot_back_mm,max_landmark_rejects,...}, progress,
# eye_corners (model|detected), eye_corner_every, eye_corner_samples, eye_corner_stop_se_px, eye_corner_min_samples,
# eye_corner_box (detect|tracked),
# eye_corner_thread (the detections beside the frame loop), eye_corner_upsample (null = headpose.dlib_upsample),
# conversation.{seed,duration_s,fps,identity,...}; session.{jobs,only,participants_dir,video_grid,vfoa.*} for a
# session folder, docs/analysis.md "Sessions").
defaults:
  - analysis_schema
  - _self_
