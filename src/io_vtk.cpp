// VTK XML output for ParaView: particles as vertices (.vtu) with radius, velocity, force,
// coordination and rattler flag; the contact network as lines (.vtp) with the normal force;
// a .pvd collection per series.
#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPolyDataWriter.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <filesystem>
#include <sstream>

#include "grainstate/io.hpp"

namespace gs {
namespace {

vtkNew<vtkDoubleArray> vectors(const char* name, const std::vector<Vec3d>& v) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(3);
  a->SetNumberOfTuples(static_cast<vtkIdType>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) a->SetTuple(static_cast<vtkIdType>(i), v[i].data());
  return a;
}

template <class Writer, class Data>
void write_atomic(Data* data, const std::string& path) {
  const std::string tmp = path + ".tmp";
  vtkNew<Writer> w;
  w->SetFileName(tmp.c_str());
  w->SetInputData(data);
  w->SetDataModeToAppended();
  w->EncodeAppendedDataOff();
  std::error_code ec;
  if (w->Write() != 1 || w->GetErrorCode() != 0) {
    std::filesystem::remove(tmp, ec);
    throw IoError(fmt::format("writing VTK file '{}' failed (disk full or file size limit?)", path));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw IoError(fmt::format("cannot write VTK file '{}': {}", path, ec.message()));
  }
}

}  // namespace

VtkFrame write_vtk_frame(const std::string& dir, const std::string& stem, int index, const Snapshot& s,
                         const analysis::Measurements& m) {
  const auto& p = s.state.particles;
  const auto n = static_cast<vtkIdType>(p.size());
  VtkFrame frame{fmt::format("{}_{:05d}.vtu", stem, index), fmt::format("{}_contacts_{:05d}.vtp", stem, index),
                 s.state.time};

  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(n);
  for (vtkIdType i = 0; i < n; ++i) pts->SetPoint(i, p.position[i].data());
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(pts);
  grid->Allocate(n);
  for (vtkIdType i = 0; i < n; ++i) grid->InsertNextCell(1 /*VTK_VERTEX*/, 1, &i);
  vtkNew<vtkDoubleArray> radius;
  radius->SetName("radius");
  vtkNew<vtkIntArray> coord, ratt, id;
  coord->SetName("coordination");
  ratt->SetName("rattler");
  id->SetName("id");
  for (vtkIdType i = 0; i < n; ++i) {
    radius->InsertNextValue(p.radius[i]);
    coord->InsertNextValue(m.backbone.coordination.empty() ? 0 : m.backbone.coordination[i]);
    ratt->InsertNextValue(m.backbone.rattler.empty() ? 0 : m.backbone.rattler[i]);
    id->InsertNextValue(static_cast<int>(p.id[i]));
  }
  auto* pd = grid->GetPointData();
  pd->AddArray(radius);
  pd->AddArray(vectors("velocity", p.velocity));
  std::vector<Vec3d> force = s.force;
  force.resize(p.size(), Vec3d{0, 0, 0});
  pd->AddArray(vectors("force", force));
  pd->AddArray(coord);
  pd->AddArray(ratt);
  pd->AddArray(id);
  pd->SetActiveScalars("radius");
  write_atomic<vtkXMLUnstructuredGridWriter>(grid.Get(), dir + "/" + frame.particles);

  // contacts: a segment from centre i to centre i + branch (periodic images drawn from i's side)
  vtkNew<vtkPoints> cp;
  cp->SetDataTypeToDouble();
  vtkNew<vtkCellArray> lines;
  vtkNew<vtkDoubleArray> fn, ov;
  fn->SetName("normal_force");
  ov->SetName("overlap");
  vtkNew<vtkIntArray> active;
  active->SetName("force_carrying");
  for (std::size_t c = 0; c < s.contacts.size(); ++c) {
    const auto& k = s.contacts[c];
    const auto& a = p.position[k.i];
    const double b[3] = {a[0] + k.branch[0], a[1] + k.branch[1], a[2] + k.branch[2]};
    vtkIdType ids[2] = {cp->InsertNextPoint(a.data()), cp->InsertNextPoint(b)};
    lines->InsertNextCell(2, ids);
    fn->InsertNextValue(k.normal_force);
    ov->InsertNextValue(k.overlap);
    active->InsertNextValue(m.backbone.active_contact.empty() ? 1 : m.backbone.active_contact[c]);
  }
  vtkNew<vtkPolyData> net;
  net->SetPoints(cp);
  net->SetLines(lines);
  net->GetCellData()->AddArray(fn);
  net->GetCellData()->AddArray(ov);
  net->GetCellData()->AddArray(active);
  net->GetCellData()->SetActiveScalars("normal_force");
  write_atomic<vtkXMLPolyDataWriter>(net.Get(), dir + "/" + frame.contacts);
  return frame;
}

void write_pvd(const std::string& path, const std::vector<VtkFrame>& frames, std::string VtkFrame::*file) {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
  for (const auto& f : frames)
    os << fmt::format("    <DataSet timestep=\"{:.10g}\" part=\"0\" file=\"{}\"/>\n", f.time,
                      f.*file);
  os << "  </Collection>\n</VTKFile>\n";
  write_text_file(path, os.str());
}

}  // namespace gs
