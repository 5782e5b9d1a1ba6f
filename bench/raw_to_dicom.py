"""A raw float32 volume as a DICOM series (pydicom, Debian's python3-pydicom): one int16 CT
slice a z index, stored = round(SCALE x value), rows along +x, columns along +y, the slices
SPACING_Z apart along +z. For the MPI test (tests/mpi_render.sh) and bench/run_mpi.sh's DICOM
row, where each rank decodes only its brick's slices.

Usage: python3 bench/raw_to_dicom.py RAW NX NY NZ SPACING_X SPACING_Y SPACING_Z OUT_DIR [--scale S]
"""
import argparse
import os

import numpy as np
from pydicom.dataset import FileDataset, FileMetaDataset
from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid


def main():
    p = argparse.ArgumentParser()
    p.add_argument("raw")
    p.add_argument("dims", nargs=3, type=int)
    p.add_argument("spacing", nargs=3, type=float)
    p.add_argument("out")
    p.add_argument("--scale", type=float, default=1000)
    a = p.parse_args()
    nx, ny, nz = a.dims
    v = np.fromfile(a.raw, dtype="<f4").reshape(nz, ny, nx)
    stored = np.clip(np.round(v * a.scale), -32768, 32767).astype("<i2")
    os.makedirs(a.out, exist_ok=True)
    series = generate_uid(entropy_srcs=[a.raw, "series"])  # deterministic
    for k in range(nz):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = CTImageStorage
        meta.MediaStorageSOPInstanceUID = generate_uid(entropy_srcs=[a.raw, str(k)])
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        path = os.path.join(a.out, f"s{k:04d}.dcm")
        ds = FileDataset(path, {}, file_meta=meta, preamble=b"\0" * 128)
        ds.is_little_endian, ds.is_implicit_VR = True, False
        ds.SOPClassUID, ds.SOPInstanceUID, ds.SeriesInstanceUID = CTImageStorage, meta.MediaStorageSOPInstanceUID, series
        ds.Modality = "CT"
        ds.Rows, ds.Columns, ds.SamplesPerPixel, ds.PhotometricInterpretation = ny, nx, 1, "MONOCHROME2"
        ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 1
        ds.PixelSpacing = [a.spacing[1], a.spacing[0]]  # (between rows, between columns)
        ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
        ds.ImagePositionPatient = [0, 0, a.spacing[2] * k]
        ds.PixelData = stored[k].tobytes()
        ds.save_as(path, write_like_original=False)


if __name__ == "__main__":
    main()
