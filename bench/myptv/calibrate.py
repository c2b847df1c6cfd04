# Calibrate MyPTV Tsai cameras from true plate-dot (world mm, pixel) pairs.
# Initial guess: linear DLT decomposed into Tsai (O, theta, f, xh, yh); then MyPTV's
# calibrate_Tsai.searchCalibration(fix_f=False) + fineCalibration (quadratic correction).
import os, sys; sys.path.insert(0, os.environ['MYPTV_SRC'])
import numpy as np, h5py
from scipy.linalg import rq
from myptv.TsaiModel.camera import camera_Tsai
from myptv.TsaiModel.calibrate import calibrate_Tsai
g = h5py.File('views/truth.h5', 'r')
W, H = 1024, 128
for ci in range(3):
    X, U = [], []
    for v in g['views']:
        m = g['views'][v]['in_image'][ci] == 1
        X.append(g['views'][v]['position'][()][m]*1000.0); U.append(g['views'][v]['projected'][ci][m])
    X = np.vstack(X); U = np.vstack(U)
    # cal_points file, MyPTV format: x_img y_img X Y Z
    np.savetxt('run/cam%d_cal_points'%(ci+1), np.hstack([U, X]), fmt='%.6f', delimiter='\t')
    A = []
    for (x,y,z),(u,w) in zip(X,U):
        A.append([x,y,z,1,0,0,0,0,-u*x,-u*y,-u*z,-u]); A.append([0,0,0,0,x,y,z,1,-w*x,-w*y,-w*z,-w])
    P = np.linalg.svd(np.array(A))[2][-1].reshape(3,4)
    K, R = rq(P[:, :3]); S = np.diag(np.sign(np.diag(K))); K = K@S; R = S@R
    t = np.linalg.solve(K, P[:, 3])
    if np.linalg.det(R) < 0: R = -R; t = -t
    O = -R.T@t
    if (R@(X[0]-O))[2] < 0: print('warning: behind camera')
    K = K/K[2,2]
    ty = np.arcsin(np.clip(R[0,2], -1, 1)); tx = np.arctan2(-R[1,2], R[2,2]); tz = np.arctan2(-R[0,1], R[0,0])
    cam = camera_Tsai('cam%d'%(ci+1)); cam.resolution = (W, H)
    cam.O = O; cam.theta = np.array([tx,ty,tz]); cam.f = 0.5*(K[0,0]+K[1,1])
    cam.xh = K[0,2]-W/2; cam.yh = K[1,2]-H/2; cam.calc_R()
    cal = calibrate_Tsai(cam, list(X), list(U))
    print(cam.name, 'points', len(X), 'DLT-init err px %.3f'%cal.mean_squared_err(), 'f', cam.f)
    for it in range(3):
        cal.searchCalibration(maxiter=5000, fix_f=False)
        print('  after search: %.4f px'%cal.mean_squared_err())
        cal.fineCalibration(maxiter=4000)
        print('  after fine:   %.4f px'%cal.mean_squared_err())
    cam.save('run')
    print(cam)
