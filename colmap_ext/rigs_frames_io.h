#pragma once
// COLMAP 4's rigs.bin and frames.bin (ReadRigsBinary / WriteRigsBinary /
// ReadFramesBinary / WriteFramesBinary in
// src/colmap/scene/reconstruction_io_binary.cc at tag 4.1.1). DeepAAT has
// one camera per rig and one image per frame: the files are made from the
// images' frame_id / rig_id (internal to colmap_ext; model_io.h uses them).
#include <string>

#include "colmap_ext/model.h"

namespace deepaat {

// The two files' bytes for `model`, as COLMAP 4.1.1 writes them: rigs sorted
// by id, each with its camera as reference sensor; one frame per image,
// sorted by frame id, its rig_from_world the image's cam_from_world. When
// the images' ids do not describe one-camera rigs and one-image frames
// (none given, or a multi-camera rig mapped camera by camera), every image
// gets COLMAP 4's own default instead: rig id = camera id, frame id = image id.
std::string RigsBinary(const SparseModel& model);
std::string FramesBinary(const SparseModel& model);

// Reads DIR/rigs.bin and DIR/frames.bin into the images' frame_id / rig_id;
// Error naming the file if they are corrupt or name images, cameras or
// rigs the model lacks.
void ReadRigsAndFramesBinary(const std::string& rigs_path, const std::string& frames_path,
                             SparseModel* model);

}  // namespace deepaat
