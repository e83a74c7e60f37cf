set(TEXRES_BAKE_WEBP_CASES)
if(TEXRES_WITH_WEBP)
  set(TEXRES_BAKE_WEBP_CASES webp_resized)
endif()
texres_test(bake shared_scenes_validate stained_glass_lamp glb_in_glb_out uris_stay_inside failures_leave_nothing
  out_dir_rules shared_image_written_once fold_normal_variance procedural_synthesized
  conformance obj_bakes_to_gltf scene_save_validates
  undecodable_kept jpeg_data_quality ${TEXRES_BAKE_WEBP_CASES})
