#!/usr/bin/env python3
"""Writes a small CT DICOM series with pydicom (an independent writer): 4 slices of 5 x 3
16-bit samples, value = x + 10 y + 100 z, pixel spacing 0.5 (rows) x 0.25 (columns) mm,
slices 2 mm apart from z = 7, origin (-3, 4, 7) in the patient frame, identity orientation.
Usage: write_dicom_series.py DIR"""
import os, sys
import numpy as np
import pydicom
from pydicom.dataset import Dataset, FileDataset, FileMetaDataset
from pydicom.uid import ExplicitVRLittleEndian, generate_uid

out = sys.argv[1]
os.makedirs(out, exist_ok=True)
series, study, frame = generate_uid(), generate_uid(), generate_uid()
for z in range(4):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = "1.2.840.10008.5.1.4.1.1.2"  # CT Image Storage
    meta.MediaStorageSOPInstanceUID = generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = FileDataset(None, {}, file_meta=meta, preamble=b"\0" * 128)
    ds.SOPClassUID = meta.MediaStorageSOPClassUID
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    ds.PatientName = "Phantom^Test"
    ds.PatientID = "0"
    ds.StudyInstanceUID, ds.SeriesInstanceUID, ds.FrameOfReferenceUID = study, series, frame
    ds.SeriesNumber, ds.InstanceNumber = 1, z + 1
    ds.ImagePositionPatient = [-3.0, 4.0, 7.0 + 2.0 * z]
    ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
    ds.PixelSpacing = [0.5, 0.25]  # row spacing (y), column spacing (x)
    ds.SliceThickness = 2.0
    ds.Rows, ds.Columns = 3, 5
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 1
    ds.RescaleIntercept, ds.RescaleSlope = 0, 1
    pixels = np.array([[x + 10 * y + 100 * z for x in range(5)] for y in range(3)], dtype=np.int16)
    ds.PixelData = pixels.tobytes()
    ds.is_little_endian, ds.is_implicit_VR = True, False
    ds.save_as(os.path.join(out, "slice%02d.dcm" % z), write_like_original=False)
