"""A NIfTI-1 volume (nibabel; axis-aligned, RAS, as mricron's templates) as a DICOM series of
the same anatomy (pydicom): one uint16 MR slice per superior index, positions and orientation
in DICOM's LPS, so that `volcast render` of the two gives the same default view (README, "A
volume file in one command"). Values are kept as they are (uint8 and uint16 volumes).

Usage: python3 bench/nifti_to_dicom.py IN.nii[.gz] OUT_DIR
"""
import os
import sys

import nibabel as nib
import numpy as np
from pydicom.dataset import FileDataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, MRImageStorage, generate_uid


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    src, out = sys.argv[1], sys.argv[2]
    image = nib.as_closest_canonical(nib.load(src))  # axes R, A, S
    a = np.asanyarray(image.dataobj)
    if a.ndim != 3 or a.min() < 0 or a.max() > 65535:
        sys.exit(f"{src}: expected a 3D volume of values 0 to 65535")
    affine = image.affine
    sx, sy, sz = (float(affine[i, i]) for i in range(3))
    if not np.allclose(affine[:3, :3], np.diag([sx, sy, sz])):
        sys.exit(f"{src}: expected an axis-aligned affine")
    nx, ny, nz = a.shape
    ox, oy, oz = (float(affine[i, 3]) for i in range(3))
    # LPS: L = -R, P = -A. Column c (along +L) is RAS index nx - 1 - c, row r (along +P) ny - 1 - r
    first_l, first_p = -(ox + (nx - 1) * sx), -(oy + (ny - 1) * sy)
    os.makedirs(out, exist_ok=True)
    series = generate_uid(entropy_srcs=[src, "series"])
    for k in range(nz):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = MRImageStorage
        meta.MediaStorageSOPInstanceUID = generate_uid(entropy_srcs=[src, str(k)])
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        path = os.path.join(out, f"s{k:04d}.dcm")
        ds = FileDataset(path, {}, file_meta=meta, preamble=b"\0" * 128)
        ds.is_little_endian, ds.is_implicit_VR = True, False
        ds.SOPClassUID, ds.SOPInstanceUID, ds.SeriesInstanceUID = MRImageStorage, meta.MediaStorageSOPInstanceUID, series
        ds.StudyInstanceUID = generate_uid(entropy_srcs=[src, "study"])
        ds.Modality = "MR"
        ds.Rows, ds.Columns, ds.SamplesPerPixel, ds.PhotometricInterpretation = ny, nx, 1, "MONOCHROME2"
        ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 0
        ds.PixelSpacing = [sy, sx]  # (row spacing, column spacing)
        ds.SliceThickness = sz
        ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]  # rows along +L, columns along +P
        ds.ImagePositionPatient = [first_l, first_p, oz + k * sz]
        ds.InstanceNumber = k + 1
        pixels = a[::-1, ::-1, k].T.astype("<u2")  # [r, c] = RAS (nx - 1 - c, ny - 1 - r)
        ds.PixelData = np.ascontiguousarray(pixels).tobytes()
        ds.save_as(path, write_like_original=False)


if __name__ == "__main__":
    main()
