# writes run/params_file.yml (segmentation per camera via placeholders, matching, tracking)
import sys
thr = sys.argv[1] if len(sys.argv)>1 else '30'
maxerr = sys.argv[2] if len(sys.argv)>2 else '0.4'
blur = sys.argv[3] if len(sys.argv)>3 else '0.5'
seg = '''- segmentation:
    Number_of_images: None
    image_start: 0
    images_folder: Images_CAM
    single_image_name: 000000.tif
    image_extension: '.tif'
    raw_format: False
    multiprocessing: False
    shape: particles
    mask: 1.0
    ROI: None
    plot_result: False
    threshold: %s
    remove_background: False
    equilization_map: None
    DoG_sigmas: None
    median: None
    blur_sigma: %s
    local_filter: None
    min_xsize: 1.0
    min_ysize: 1.0
    min_mass: 50.0
    max_xsize: 8.0
    max_ysize: 8.0
    max_mass: None
    method: labeling
    particle_size: 3
    save_name: blobs_CAM
''' % (thr, blur)
rest = '''
- matching:
    blob_files: blobs_cam1, blobs_cam2, blobs_cam3
    frame_start: 0
    N_frames: None
    march_forwards: True
    march_backwards: True
    camera_names: cam1, cam2, cam3
    ROI: -45.0, 45.0, -5.0, 15.0, -10.0, 1010.0
    voxel_size: 20
    N0: 100
    max_err: %s
    min_cam_match: 3
    save_name: particles

- tracking:
    particles_file_name: particles
    method: multiframe
    frame_start: 0
    N_frames: None
    d_max: 2.0
    dv_max: 1.0
    max_dt: 3
    Ns: 5
    NSR_threshold: 0.25
    mean_flow: [0.0, 0.0, 0.75]
    plot_candidate_graph: False
    save_name: trajectories
''' % maxerr
for i in (1,2,3):
    open('run/params_seg_cam%d.yml'%i,'w').write(seg.replace('CAM','cam%d'%i))
open('run/params_file.yml','w').write(rest)
